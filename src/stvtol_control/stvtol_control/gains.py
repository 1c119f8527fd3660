"""Observer gains from a bandwidth ω_o and the discrete stability check (docs/design.md §7).

* LESO/LESOF: (β₁, β₂, β₃) = (3ω_o, 3ω_o², ω_o³) — error poles at −ω_o (triple).
* SCFO: per channel, the nominal error dynamics with the Jacobians frozen at hover,

      ė₁ = e₂ − β₁e₁,  ė₂ = e₃ − β₂e₁,  ė₃ = j₁e₂ + j₂e₃ + e₄ − β₃e₁,  ė₄ = −β₄e₁,

  get their four poles placed at −ω_o·r_i (r = ``pole_ratios``, default all 1). Repeated poles
  use Ackermann's formula L = p(A)·O⁻¹·eₙ (scipy.linalg.solve); distinct poles use
  ``scipy.signal.place_poles``. With j₁ = j₂ = 0 and r = 1 this is (4ω_o, 6ω_o², 4ω_o³, ω_o⁴).
* The observers are discretised as predict (forward Euler over Δt with the previous command)
  then correct (output injection Δt·β·e_k with the innovation of the newest measurement y_k),
  so the linear error dynamics propagate with Φ = (I − Δt·L C)(I + Δt·A₀), A₀ the full coupled
  2-channel open-loop error matrix (off-diagonal Jacobian terms included). An observer is
  accepted only if the spectral radius ρ(Φ) < 1 − margin, otherwise
  :class:`ObserverStabilityError` names the gains, Δt and ρ. Bounds at the defaults
  (200 Hz, hover Jacobians), measured by ``test_gains``: LESO is stable up to ω_o = 107 rad/s
  (ω_o·Δt = 0.54), SCFO up to 79 rad/s (0.40); the default ω_o = 20 rad/s gives 0.1.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

#: ρ(Φ) must stay below 1 − this margin to be called stable.
STABILITY_MARGIN = 1e-3


class ObserverStabilityError(ValueError):
    """The gains/rate make the discrete observer error dynamics unstable (or are invalid)."""


def leso_gains(omega: float) -> Array:
    """(β₁, β₂, β₃) = (3ω, 3ω², ω³) for bandwidth ω [rad/s]."""
    _check_omega(omega)
    return np.array([3.0 * omega, 3.0 * omega**2, omega**3])


def _check_omega(omega: float) -> None:
    if not (np.isfinite(omega) and omega > 0.0):
        raise ObserverStabilityError(f"observer bandwidth ω_o = {omega} rad/s must be > 0")


def scfo_channel_matrix(j1: float, j2: float) -> Array:
    """The open-loop (β = 0) SCFO error matrix of one channel, states (e₁, e₂, e₃, e₄)."""
    return np.array([[0.0, 1.0, 0.0, 0.0],
                     [0.0, 0.0, 1.0, 0.0],
                     [0.0, j1, j2, 1.0],
                     [0.0, 0.0, 0.0, 0.0]])


def scfo_channel_gains(omega: float, j1: float = 0.0, j2: float = 0.0,
                       pole_ratios: ArrayLike = (1.0, 1.0, 1.0, 1.0)) -> Array:
    """(β₁, β₂, β₃, β₄) placing the channel's error poles at −ω·r_i."""
    _check_omega(omega)
    ratios = np.asarray(pole_ratios, dtype=float)
    if ratios.shape != (4,) or np.any(ratios <= 0.0) or not np.all(np.isfinite(ratios)):
        raise ObserverStabilityError(f"pole_ratios {ratios.tolist()} must be 4 positive numbers")
    poles = -omega * ratios
    a = scfo_channel_matrix(j1, j2)
    c = np.array([[1.0, 0.0, 0.0, 0.0]])
    if len(np.unique(np.round(ratios, 12))) == 4:
        # Observer design as the dual state-feedback problem (Aᵀ, Cᵀ). Imported here:
        # scipy.signal takes ≈ 0.7 s to import, and the default design (equal poles) does not
        # need it — every observer node start would pay it.
        from scipy.signal import place_poles

        placed = place_poles(a.T, c.T, poles)
        return placed.gain_matrix.ravel().astype(float)
    # Ackermann: L = p(A) O⁻¹ e₄ with p(s) = Π (s − p_i).
    observability = np.vstack([c @ np.linalg.matrix_power(a, k) for k in range(4)])
    coefficients = np.real(np.poly(poles))
    p_of_a = sum(coef * np.linalg.matrix_power(a, 4 - k) for k, coef in enumerate(coefficients))
    unit = np.zeros(4)
    unit[-1] = 1.0
    return p_of_a @ scipy.linalg.solve(observability, unit)


def scfo_gains(omega: float, j1: ArrayLike, j2: ArrayLike,
               pole_ratios: ArrayLike = (1.0, 1.0, 1.0, 1.0)) -> Array:
    """Gains of both channels, shape (2, 4), from the diagonal of J₁, J₂ (2×2 each)."""
    j1 = np.asarray(j1, dtype=float)
    j2 = np.asarray(j2, dtype=float)
    return np.stack([scfo_channel_gains(omega, j1[i, i], j2[i, i], pole_ratios)
                     for i in range(2)])


def open_loop_matrix(order: int, j1: ArrayLike | None = None,
                     j2: ArrayLike | None = None) -> Array:
    """A₀: the coupled 2-channel error matrix with β = 0; states (e₁, e₂, …), blocks (θ, z).

    ``order`` 3 = LESO, 4 = SCFO. J₁, J₂ (when given: the SCFO models them) enter the e₃ row;
    a LESO passes none (its x̂₃ equation has no model terms).
    """
    size = 2 * order
    a = np.zeros((size, size))
    eye = np.eye(2)
    for k in range(order - 1):
        a[2 * k:2 * k + 2, 2 * k + 2:2 * k + 4] = eye  # ė_k ∋ e_{k+1}
    if order >= 3:
        if j1 is not None:
            a[4:6, 2:4] += np.asarray(j1, dtype=float)
        if j2 is not None:
            a[4:6, 4:6] += np.asarray(j2, dtype=float)
    return a


def injection_matrix(gains: ArrayLike) -> Array:
    """L (2n × 2): output injection of the per-channel gains (shape (2, n))."""
    beta = np.asarray(gains, dtype=float)
    order = beta.shape[1]
    injection = np.zeros((2 * order, 2))
    for k in range(order):
        injection[2 * k:2 * k + 2, :] = np.diag(beta[:, k])
    return injection


def error_matrix(gains: ArrayLike, j1: ArrayLike | None = None,
                 j2: ArrayLike | None = None) -> Array:
    """Continuous error matrix A_e = A₀ − L C of the coupled observer (C picks e₁)."""
    beta = np.asarray(gains, dtype=float)
    a = open_loop_matrix(beta.shape[1], j1, j2)
    a[:, 0:2] -= injection_matrix(beta)
    return a


def discrete_error_propagation(gains: ArrayLike, dt: float, j1: ArrayLike | None = None,
                               j2: ArrayLike | None = None) -> Array:
    """Φ = (I − Δt·L C)(I + Δt·A₀): one predict (Euler) + correct (y_k) step of the error."""
    beta = np.asarray(gains, dtype=float)
    a0 = open_loop_matrix(beta.shape[1], j1, j2)
    size = a0.shape[0]
    correction = np.eye(size)
    correction[:, 0:2] -= dt * injection_matrix(beta)
    return correction @ (np.eye(size) + dt * a0)


def discrete_spectral_radius(gains: ArrayLike, dt: float, j1: ArrayLike | None = None,
                             j2: ArrayLike | None = None) -> float:
    """ρ(Φ) of :func:`discrete_error_propagation`."""
    phi = discrete_error_propagation(gains, dt, j1, j2)
    return float(np.max(np.abs(scipy.linalg.eigvals(phi))))


def check_discrete_stability(name: str, gains: ArrayLike, dt: float,
                             j1: ArrayLike | None = None, j2: ArrayLike | None = None) -> float:
    """Return ρ, or raise :class:`ObserverStabilityError` naming the observer, gains and Δt."""
    if not (np.isfinite(dt) and dt > 0.0):
        raise ObserverStabilityError(f"{name}: update period Δt = {dt} s must be > 0")
    beta = np.asarray(gains, dtype=float)
    if not np.all(np.isfinite(beta)):
        raise ObserverStabilityError(f"{name}: non-finite gains {beta.tolist()}")
    rho = discrete_spectral_radius(beta, dt, j1, j2)
    if not rho < 1.0 - STABILITY_MARGIN:
        raise ObserverStabilityError(
            f"{name}: discrete error dynamics unstable at Δt = {dt:g} s (rate {1.0 / dt:g} Hz): "
            f"spectral radius ρ(Φ) = {rho:.4f} ≥ {1.0 - STABILITY_MARGIN}; "
            f"gains per channel {np.array2string(beta, precision=4)}; lower ω_o or raise the rate"
        )
    return rho
