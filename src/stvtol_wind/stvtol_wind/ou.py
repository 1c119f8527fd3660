"""Ornstein–Uhlenbeck (first-order Gauss–Markov) processes, discretised exactly.

Continuous model (docs/design.md §6, lumped mode): η̇ = −η/T + σ√(2/T)·ξ with ξ unit white noise,
stationary variance σ², autocorrelation R(τ) = σ² exp(−|τ|/T). Exact discretisation over a
step Δt (no Euler error, any Δt): η_{k+1} = a η_k + σ√(1 − a²) ξ_k with a = exp(−Δt/T).

The state is kept normalised (unit variance, z = η/σ) so that σ can change between steps
without a transient; the output is σ·z. The process starts from its stationary distribution
(z₀ ~ N(0, 1)) unless ``stationary_start`` is false (z₀ = 0). The step and the output are the
compiled kernels of :mod:`stvtol_wind.kernels.ou`, called for a batch and for one run alike
(one run is a batch of one row), with the row's normals drawn here in the same order as ever.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_wind.checks import array_non_negative, array_positive
from stvtol_wind.kernels.ou import ou_output_rows, ou_step_rows
from stvtol_wind.noise import RowNormals


class OrnsteinUhlenbeck:
    """``width`` independent OU channels per batch row; state shape ``batch_shape + (width,)``.

    ``sigma`` (≥ 0) and ``time_constant`` T [s] (> 0) broadcast to that shape. ``noise`` is the
    per-row generator set (one draw of ``width`` normals per step, plus one at start).
    """

    def __init__(
        self,
        sigma: ArrayLike,
        time_constant: ArrayLike,
        noise: RowNormals,
        width: int,
        stationary_start: bool = True,
    ) -> None:
        self.shape = noise.batch_shape + (int(width),)
        self._noise = noise
        self._rows = (noise.size, int(width))
        self.set_sigma(sigma)
        self.set_time_constant(time_constant)
        initial = noise.draw(int(width)).reshape(self._rows)
        self._z = np.ascontiguousarray(initial) if stationary_start else np.zeros(self._rows)
        self._update_value()

    def _as_rows(self, values: NDArray[np.float64]) -> NDArray[np.float64]:
        """``values`` broadcast to ``batch_shape + (width,)`` as a C-contiguous (B, width)."""
        return np.ascontiguousarray(np.broadcast_to(values, self.shape).reshape(self._rows))

    def _update_value(self) -> None:
        self._value = np.empty(self._rows)
        ou_output_rows(self._z, self._sigma, self._value)

    @property
    def value(self) -> NDArray[np.float64]:
        """Current output η = σ·z, shape ``batch_shape + (width,)``."""
        return self._value.reshape(self.shape)

    @property
    def sigma(self) -> NDArray[np.float64]:
        """σ per channel, shape ``batch_shape + (width,)``."""
        return self._sigma.reshape(self.shape)

    @property
    def time_constant(self) -> NDArray[np.float64]:
        """T [s] per channel, shape ``batch_shape + (width,)``."""
        return self._time_constant.reshape(self.shape)

    def set_sigma(self, sigma: ArrayLike) -> None:
        """Change the stationary standard deviation (takes effect immediately)."""
        self._sigma = self._as_rows(array_non_negative("sigma", sigma))
        if hasattr(self, "_z"):
            self._update_value()

    def set_time_constant(self, time_constant: ArrayLike) -> None:
        """Change T [s] (> 0) for the following steps."""
        self._time_constant = self._as_rows(array_positive("time_constant", time_constant))

    def step(self, dt: ArrayLike) -> NDArray[np.float64]:
        """Advance by Δt [s] (≥ 0, broadcastable) exactly and return the new output."""
        dt_rows = self._as_rows(array_non_negative("dt", dt))
        xi = np.ascontiguousarray(self._noise.draw(self.shape[-1]).reshape(self._rows))
        ou_step_rows(self._z, dt_rows, self._time_constant, xi)
        self._update_value()
        return self.value
