"""The paper's lumped Dryden disturbance (§4.2; docs/design.md §6 "Lumped mode").

d_q [rad/s²] and d_w [m/s²] are independent first-order shaping-filter outputs,
η̇ = −(V/L)η + σ√(2V/L)·ξ, i.e. OU processes with stationary variance σ² and correlation time
T = L/V, discretised exactly: η_{k+1} = a η_k + σ√(1−a²) ξ_k, a = exp(−VΔt/L)
(see :mod:`stvtol_wind.ou`). Channel order in every array: (d_q, d_w).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_wind.checks import non_negative, positive
from stvtol_wind.noise import RowNormals
from stvtol_wind.ou import OrnsteinUhlenbeck

#: Index of d_q and d_w in the last axis of :meth:`LumpedDryden.value`.
D_Q, D_W = 0, 1


@dataclass(frozen=True)
class LumpedDrydenParameters:
    """σ_q [rad/s²], L_q [m], σ_w [m/s²], L_w [m], airspeed V [m/s]; validated on creation."""

    sigma_q: float = 1.0
    length_q: float = 10.0
    sigma_w: float = 0.5
    length_w: float = 20.0
    airspeed: float = 5.0

    def __post_init__(self) -> None:
        non_negative("sigma_q", self.sigma_q)
        non_negative("sigma_w", self.sigma_w)
        positive("length_q", self.length_q)
        positive("length_w", self.length_w)
        positive("airspeed", self.airspeed)

    @property
    def sigmas(self) -> NDArray[np.float64]:
        """(σ_q, σ_w)."""
        return np.array([self.sigma_q, self.sigma_w])

    @property
    def correlation_times(self) -> NDArray[np.float64]:
        """(L_q/V, L_w/V) [s]."""
        return np.array([self.length_q, self.length_w]) / self.airspeed


class LumpedDryden:
    """Batch of lumped disturbances; ``seeds`` int or array (its shape is the batch shape)."""

    def __init__(self, parameters: LumpedDrydenParameters, seeds: ArrayLike) -> None:
        self.parameters = parameters
        self._process = OrnsteinUhlenbeck(
            parameters.sigmas, parameters.correlation_times, RowNormals(seeds), width=2
        )

    @property
    def value(self) -> NDArray[np.float64]:
        """Current (d_q, d_w), shape ``batch_shape + (2,)``."""
        return self._process.value

    def set_parameters(self, parameters: LumpedDrydenParameters) -> None:
        """Apply new σ, L, V from the next step on (σ immediately)."""
        self.parameters = parameters
        self._process.set_sigma(parameters.sigmas)
        self._process.set_time_constant(parameters.correlation_times)

    def step(self, dt: ArrayLike) -> NDArray[np.float64]:
        """Advance by Δt [s] and return (d_q, d_w)."""
        return self._process.step(np.asarray(dt, dtype=float)[..., None])
