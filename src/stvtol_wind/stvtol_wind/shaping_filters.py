"""Dryden shaping filters (MIL-F-8785C, docs/design.md §6) and their exact discretisation.

Spectra (one-sided in temporal frequency ω [rad/s], ∫₀^∞ Φ dω = σ², airspeed V):

    Φ_u(ω) = σ_u² (2L_u/πV) / (1 + (L_u ω/V)²)
    Φ_v(ω) = σ_v² (L_v/πV) (1 + 3(L_v ω/V)²) / (1 + (L_v ω/V)²)²     (Φ_w likewise with L_w)

Filters driven by unit-intensity white noise ξ (E[ξ(t)ξ(t')] = δ(t−t'), so Φ = |G(jω)|²/π):

    G_u(s) = σ_u √(2L_u/V) / (1 + (L_u/V)s)                      first order
    G_w(s) = σ_w √(L_w/V) (1 + √3 (L_w/V)s) / (1 + (L_w/V)s)²     standard second-order form
    first-order simplification for v, w: G(s) = σ √(2L/V) / (1 + (L/V)s)
        (variance σ², correlation time L/V — the paper's and the lumped mode's form)

Normalised form. With T = L/V and the dimensionless time τ = t/T (distance flown in scale
lengths), y(t) = σ·z(t/T) where z is the output of the unit-variance filter
G₀(s) = √2/(1+s) or (1+√3 s)/(1+s)². Its state space (A₀, B₀, C₀) comes from
``scipy.signal.TransferFunction(...).to_ss()``. Over a step the filter state advances by
r = VΔt/L dimensionless time; the exact discretisation (Van Loan) is

    x_{k+1} = Φ(r) x_k + w_k,  Φ = e^{A₀r},  w_k ~ N(0, Q(r)),  Q = ∫₀^r e^{A₀s}B₀B₀ᵀe^{A₀ᵀs} ds,

evaluated in closed form by the compiled kernels of :mod:`stvtol_wind.kernels.shaping` (the
Dryden step calls the same ones). The state is dimensionless, so V, L and σ may change between
steps (frozen-turbulence reading: the state is a function of the distance flown).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.signal
from numpy.typing import ArrayLike, NDArray

from stvtol_wind.kernels.shaping import discretisation_rows

SQRT3 = np.sqrt(3.0)
FIRST_ORDER = "first_order"
SECOND_ORDER = "second_order"


def normalised_transfer_function(order: str) -> scipy.signal.TransferFunction:
    """Unit-variance shaping filter G₀(s) in dimensionless time (T = 1, σ = 1)."""
    if order == FIRST_ORDER:
        return scipy.signal.TransferFunction([np.sqrt(2.0)], [1.0, 1.0])
    if order == SECOND_ORDER:
        return scipy.signal.TransferFunction([SQRT3, 1.0], [1.0, 2.0, 1.0])
    raise ValueError(
        f"shaping filter order = {order!r} must be '{FIRST_ORDER}' or '{SECOND_ORDER}'"
    )


def transfer_function(order: str, sigma: float, length: float, airspeed: float) -> scipy.signal.lti:
    """Dimensional G(s) for σ [m/s], L [m], V [m/s]: σ√T·G₀(Ts) with T = L/V."""
    normalised = normalised_transfer_function(order)
    T = length / airspeed
    num = np.asarray(normalised.num, dtype=float)
    den = np.asarray(normalised.den, dtype=float)
    # s → T·s scales the coefficient of s^p by T^p (coefficients are highest power first).
    num_scaled = sigma * np.sqrt(T) * num * T ** np.arange(len(num) - 1, -1, -1)
    den_scaled = den * T ** np.arange(len(den) - 1, -1, -1)
    return scipy.signal.TransferFunction(num_scaled, den_scaled)


def psd_first_order(omega: ArrayLike, sigma: float, length: float, airspeed: float) -> NDArray:
    """Φ_u(ω) [(m/s)²/(rad/s)] = σ²(2L/πV)/(1 + (Lω/V)²) (also the first-order option)."""
    x = np.asarray(omega, dtype=float) * length / airspeed
    return sigma**2 * (2.0 * length / (np.pi * airspeed)) / (1.0 + x**2)


def psd_second_order(omega: ArrayLike, sigma: float, length: float, airspeed: float) -> NDArray:
    """Φ_v, Φ_w(ω) = σ²(L/πV)(1 + 3(Lω/V)²)/(1 + (Lω/V)²)²."""
    x = np.asarray(omega, dtype=float) * length / airspeed
    return sigma**2 * (length / (np.pi * airspeed)) * (1.0 + 3.0 * x**2) / (1.0 + x**2) ** 2


@dataclass
class NormalisedFilter:
    """Unit-variance shaping filter in dimensionless time with exact, cached discretisation."""

    order: str
    A: NDArray[np.float64] = field(init=False)
    B: NDArray[np.float64] = field(init=False)
    C: NDArray[np.float64] = field(init=False)
    stationary_covariance: NDArray[np.float64] = field(init=False)

    def __post_init__(self) -> None:
        system = normalised_transfer_function(self.order).to_ss()
        self.A = np.asarray(system.A, dtype=float)
        self.B = np.asarray(system.B, dtype=float)
        self.C = np.asarray(system.C, dtype=float)
        if np.any(np.asarray(system.D) != 0.0):
            raise ValueError("shaping filter must be strictly proper")
        # A P + P Aᵀ + B Bᵀ = 0: the stationary state covariance (C P Cᵀ = 1 by construction).
        self.stationary_covariance = scipy.linalg.solve_continuous_lyapunov(
            self.A, -self.B @ self.B.T
        )

    @property
    def state_size(self) -> int:
        """Number of filter states n."""
        return self.A.shape[0]

    def stationary_factor(self) -> NDArray[np.float64]:
        """S with S Sᵀ = P∞ (draw x₀ = S ξ for a stationary start)."""
        return _psd_sqrt(self.stationary_covariance)

    def discretise(self, r: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(Φ(r), S(r)) with S Sᵀ = Q(r), shapes ``r.shape + (n, n)``; r ≥ 0 dimensionless."""
        r_array = np.asarray(r, dtype=float)
        n = self.state_size
        flat = np.ascontiguousarray(r_array.reshape(-1))
        transition = np.empty((flat.size, n, n))
        factor = np.empty((flat.size, n, n))
        discretisation_rows(n, flat, transition, factor)
        shape = r_array.shape + (n, n)
        return transition.reshape(shape), factor.reshape(shape)


def _psd_sqrt(matrix: NDArray[np.float64]) -> NDArray[np.float64]:
    """A square root S (S Sᵀ = M) of a symmetric positive semi-definite matrix, by its
    eigendecomposition (as the step kernels do; rounding-level negative eigenvalues → 0)."""
    eigenvalues, eigenvectors = np.linalg.eigh(matrix)
    return eigenvectors * np.sqrt(np.clip(eigenvalues, 0.0, None))[..., None, :]
