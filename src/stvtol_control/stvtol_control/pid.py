"""Cascaded PID baseline: pitch PID → deflection, altitude PID → throttle (docs/design.md §8).

Per channel c ∈ {θ, z} (measured y, rate ẏ = q or w, prefiltered reference r, ṙ):

    v_c = k_p e + k_i ∫e dt + k_d (ṙ − ẏ),     e = r − y
    u_c = u₀,c + v_c / b_c,    b = diag B(x, u_p)  (gain-scheduled where the vehicle is)

The derivative acts on the measured rate (q from the gyro, w from the mocap velocity); the
reference enters only through the prefilter's smooth ṙ, so setpoint steps cause no derivative
kick. Anti-windup: the integrator stops while the channel's output is saturated in the
direction that the error pushes (conditional integration).

Bandwidth-matching rule (fixed, not tuned per run): the PID gets the same nominal closed-loop
poles as the ESMC's linearised sliding dynamics, −λ and −k_s = −K/ε, plus the integral pole
−rλ at the disturbance-rejection corner both laws share (r = ``EsmcGains.integral_ratio``):
(s + λ)(s + k_s)(s + rλ) = s³ + k_d s² + k_p s + k_i.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_control.esmc import EsmcGains
from stvtol_control.kernels.pid import PidConstants, note_saturation_rows, pid_rows
from stvtol_control.rows import as_rows, own_state

Array = NDArray[np.float64]

@dataclass(frozen=True)
class PidGains:
    """k_p [1/s²], k_i [1/s³], k_d [1/s] per channel (θ, z) on the acceleration demand."""

    kp: tuple[float, float]
    ki: tuple[float, float]
    kd: tuple[float, float]

    @classmethod
    def matched_to(cls, esmc: EsmcGains) -> PidGains:
        """The bandwidth-matching rule: poles −λ, −K/ε, −rλ per channel."""
        lam = np.asarray(esmc.lam, float)
        ks = esmc.reaching_rate
        li = esmc.integral_ratio * lam
        kd = lam + ks + li
        kp = lam * ks + lam * li + ks * li
        ki = lam * ks * li
        return cls(tuple(kp.tolist()), tuple(ki.tolist()), tuple(kd.tolist()))

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "kd"):
            values = np.asarray(getattr(self, name), dtype=float)
            if values.shape != (2,) or np.any(values < 0.0) or not np.all(np.isfinite(values)):
                raise ValueError(f"PID {name} must be 2 finite values ≥ 0, got {values.tolist()}")


class PIDCascade:
    """Batch two-channel PID with derivative on measurement and conditional integration
    (:func:`stvtol_control.kernels.pid.pid_rows` for a batch and one run alike)."""

    def __init__(self, gains: PidGains, trim_input: ArrayLike,
                 batch_shape: tuple[int, ...] = ()) -> None:
        self.gains = gains
        self.trim_input = np.asarray(trim_input, dtype=float)
        self.constants = PidConstants(*(float(v) for v in (*gains.kp, *gains.ki, *gains.kd)),
                                      float(self.trim_input[0]), float(self.trim_input[1]))
        self.batch_shape = tuple(batch_shape)
        self.integral: Array = np.zeros(self.batch_shape + (2,))
        self._last_saturated = np.zeros(self.batch_shape + (2,), dtype=np.int64)
        self._last_direction: Array = np.zeros(self.batch_shape + (2,))

    def reset(self, integral: ArrayLike = 0.0) -> None:
        """Set ∫e per channel."""
        self.integral = np.broadcast_to(np.asarray(integral, float), self.integral.shape).copy()
        self._last_saturated = np.zeros(self.integral.shape, dtype=np.int64)

    def control(self, y: ArrayLike, rate: ArrayLike, ref: ArrayLike, ref_rate: ArrayLike,
                input_gain: ArrayLike, dt: float, integrate: bool = True) -> Array:
        """u = (δ, σ_T) before saturation; ``input_gain`` = (B₀₀, B₁₁) at (x, u_p)."""
        shape = self.batch_shape
        self.integral = own_state(self.integral, shape + (2,))
        out = np.empty(shape + (2,))
        pid_rows(self.constants, as_rows(y, shape, 2), as_rows(rate, shape, 2),
                 as_rows(ref, shape, 2), as_rows(ref_rate, shape, 2),
                 as_rows(input_gain, shape, 2), float(dt), int(integrate),
                 self.integral.reshape(-1, 2), self._last_saturated.reshape(-1, 2),
                 self._last_direction.reshape(-1, 2), out.reshape(-1, 2))
        return out

    def note_saturation(self, unsaturated: ArrayLike, saturated: ArrayLike) -> None:
        """Tell the PID what the allocation did to its last output (for anti-windup)."""
        shape = self.batch_shape
        note_saturation_rows(as_rows(unsaturated, shape, 2), as_rows(saturated, shape, 2),
                             self._last_saturated.reshape(-1, 2),
                             self._last_direction.reshape(-1, 2))

    def bumpless_from(self, command: ArrayLike, y: ArrayLike, rate: ArrayLike, ref: ArrayLike,
                      ref_rate: ArrayLike, input_gain: ArrayLike) -> None:
        """Choose ∫e so that the PID's output equals ``command`` now (law switching)."""
        g = self.gains
        error = np.asarray(ref, float) - np.asarray(y, float)
        b = np.asarray(input_gain, float)
        demand = (np.asarray(command, float) - self.trim_input) * b
        rest = np.asarray(g.kp) * error + np.asarray(g.kd) * (np.asarray(ref_rate, float)
                                                              - np.asarray(rate, float))
        ki = np.asarray(g.ki)
        self.integral = np.where(ki > 0.0, (demand - rest) / np.where(ki > 0, ki, 1.0), 0.0)
