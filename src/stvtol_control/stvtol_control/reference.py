"""Reference prefilter: smooth references with consistent derivatives (docs/design.md §8).

The controllers need x₁ᵣ, x₂ᵣ = ẋ₁ᵣ and ẋ₂ᵣ. A position setpoint (a step, a waypoint) or the
outer loop's pitch command has no usable derivatives, so each passes through a critically damped
second-order filter  r̈ = ω_r²(s − r) − 2ω_r ṙ , integrated exactly over each period with the
input held (the filter is linear: Φ = expm(A Δt), Γ from the augmented-matrix exponential,
scipy.linalg.expm). Outputs (r, ṙ, r̈).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from stvtol_control.kernels.prefilter import prefilter_rows
from stvtol_control.rows import as_column, own_state

Array = NDArray[np.float64]


class SecondOrderPrefilter:
    """Batch of critically damped prefilters with bandwidth ``omega`` [rad/s] per channel."""

    def __init__(self, omega: ArrayLike, dt: float, initial: ArrayLike) -> None:
        self.omega = np.asarray(omega, dtype=float)
        if np.any(self.omega <= 0.0) or not np.all(np.isfinite(self.omega)):
            raise ValueError(f"prefilter bandwidth {self.omega.tolist()} rad/s must be > 0")
        if not dt > 0.0:
            raise ValueError(f"prefilter period {dt} s must be > 0")
        self.dt = float(dt)
        flat = np.atleast_1d(self.omega).ravel()
        self._phi = np.empty(flat.shape + (2, 2))
        self._gamma = np.empty(flat.shape + (2,))
        for i, w in enumerate(flat):
            augmented = np.zeros((3, 3))
            augmented[:2, :2] = [[0.0, 1.0], [-w * w, -2.0 * w]]
            augmented[:2, 2] = [0.0, w * w]
            exponential = scipy.linalg.expm(augmented * self.dt)
            self._phi[i] = exponential[:2, :2]
            self._gamma[i] = exponential[:2, 2]
        self._phi = self._phi.reshape(self.omega.shape + (2, 2))
        self._gamma = self._gamma.reshape(self.omega.shape + (2,))
        self._phi_rows = np.ascontiguousarray(self._phi.reshape(-1, 4))
        self._gamma_rows = np.ascontiguousarray(self._gamma.reshape(-1, 2))
        self._omega_rows = np.ascontiguousarray(
            np.broadcast_to(self.omega, self.omega.shape).reshape(-1), dtype=np.float64)
        self.reset(initial)

    def reset(self, value: ArrayLike) -> None:
        """Start at rest at ``value``."""
        value = np.asarray(value, dtype=float)
        self.state = np.stack([value, np.zeros_like(value)], axis=-1)

    def step(self, target: ArrayLike) -> tuple[Array, Array, Array]:
        """Advance one period toward ``target``; returns (r, ṙ, r̈) at the new instant
        (:func:`stvtol_control.kernels.prefilter.prefilter_rows`)."""
        shape = self.omega.shape
        self.state = own_state(self.state, shape + (2,))
        out = np.empty(shape + (3,))
        prefilter_rows(self._phi_rows, self._gamma_rows, self._omega_rows,
                       self.state.reshape(-1, 2), as_column(target, shape), out.reshape(-1, 3))
        return out[..., 0], out[..., 1], out[..., 2]
