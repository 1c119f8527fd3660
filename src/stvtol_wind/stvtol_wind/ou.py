"""Ornstein–Uhlenbeck (first-order Gauss–Markov) processes, discretised exactly.

Continuous model (docs/design.md §6, lumped mode): η̇ = −η/T + σ√(2/T)·ξ with ξ unit white noise,
stationary variance σ², autocorrelation R(τ) = σ² exp(−|τ|/T). Exact discretisation over a
step Δt (no Euler error, any Δt): η_{k+1} = a η_k + σ√(1 − a²) ξ_k with a = exp(−Δt/T).

The state is kept normalised (unit variance, z = η/σ) so that σ can change between steps
without a transient; the output is σ·z. The process starts from its stationary distribution
(z₀ ~ N(0, 1)) unless ``stationary_start`` is false (z₀ = 0).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_wind.checks import array_non_negative, array_positive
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
        self.sigma = np.broadcast_to(array_non_negative("sigma", sigma), self.shape).copy()
        self.time_constant = np.broadcast_to(
            array_positive("time_constant", time_constant), self.shape
        ).copy()
        initial = noise.draw(int(width))
        self._z = initial if stationary_start else np.zeros(self.shape)

    @property
    def value(self) -> NDArray[np.float64]:
        """Current output η = σ·z, shape ``batch_shape + (width,)``."""
        return self.sigma * self._z

    def set_sigma(self, sigma: ArrayLike) -> None:
        """Change the stationary standard deviation (takes effect immediately)."""
        self.sigma = np.broadcast_to(array_non_negative("sigma", sigma), self.shape).copy()

    def set_time_constant(self, time_constant: ArrayLike) -> None:
        """Change T [s] (> 0) for the following steps."""
        self.time_constant = np.broadcast_to(
            array_positive("time_constant", time_constant), self.shape
        ).copy()

    def step(self, dt: ArrayLike) -> NDArray[np.float64]:
        """Advance by Δt [s] (≥ 0, broadcastable) exactly and return the new output."""
        dt_array = array_non_negative("dt", dt)
        a = np.exp(-dt_array / self.time_constant)
        xi = self._noise.draw(self.shape[-1])
        self._z = a * self._z + np.sqrt(1.0 - a * a) * xi
        return self.value
