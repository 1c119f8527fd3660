"""Exact discretisation of the unit-variance Dryden shaping filters (docs/design.md §6).

In dimensionless time (τ = t/T, T = L/V) the filters are G₀(s) = √2/(1 + s) (first order;
state space A = −1, B = 1, C = √2) and G₀(s) = (1 + √3 s)/(1 + s)² (second order;
A = [[−2, −1], [1, 0]], B = (1, 0)ᵀ, C = (√3, 1): ``scipy.signal.TransferFunction.to_ss``).
Over r = VΔt/L the state advances exactly as x ← Φ(r) x + S(r) ξ, ξ ~ N(0, I), with
Φ = e^{A r} and S Sᵀ = Q(r) = ∫₀^r e^{As} B Bᵀ e^{Aᵀs} ds (Van Loan, "Computing integrals
involving the matrix exponential", IEEE TAC 23 (1978)), here in closed form:

* first order: Φ = e^{−r}, Q = I₀;
* second order (double pole at −1, A + I nilpotent): Φ = e^{−r} [[1 − r, −r], [r, 1 + r]],
  e^{As}B = e^{−s}(1 − s, s)ᵀ, so Q = [[I₀ − 2I₁ + I₂, I₁ − I₂], [I₁ − I₂, I₂]],

with I_k(r) = ∫₀^r s^k e^{−2s} ds: I₀ = −expm1(−2r)/2, I₁ = (1 − e^{−2r}(1 + 2r))/4,
I₂ = (1 − e^{−2r}(1 + 2r + 2r²))/4 for r > 1, and for r ≤ 1 (where those differences cancel)
the alternating series I_k = Σₙ (−2)ⁿ r^{n+k+1}/(n!(n+k+1)), 30 terms (error < 10⁻²³).
S = V·diag(√max(λ, 0)) from the eigendecomposition Q = V Λ Vᵀ (LAPACK ``syevd``, as
``numpy.linalg.eigh``): robust when Q is nearly singular (tiny steps).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from stvtol_common.compiled import kernel

#: Terms of the I_k series (r ≤ 1): 2³⁰/30! < 10⁻²³.
SERIES_TERMS = 30


@kernel
def exp_moment(k: int, r: float) -> float:
    """I_k(r) = ∫₀^r s^k e^{−2s} ds for k = 1, 2 (dimensionless; module docstring)."""
    if r > 1.0:
        decay = np.exp(-2.0 * r)
        if k == 1:
            return (1.0 - decay * (1.0 + 2.0 * r)) / 4.0
        return (1.0 - decay * (1.0 + 2.0 * r + 2.0 * r * r)) / 4.0
    power = r ** (k + 1)  # r^{n+k+1}·(−2)ⁿ/n!, n = 0
    total = 0.0
    for n in range(SERIES_TERMS):
        total += power / (n + k + 1)
        power *= -2.0 * r / (n + 1)
    return total


@kernel
def first_order_step(x: float, r: float, xi: float) -> float:
    """x ← e^{−r} x + √max(I₀(r), 0)·ξ: the first-order filter over r (dimensionless)."""
    variance = -np.expm1(-2.0 * r) / 2.0
    return np.exp(-r) * x + np.sqrt(max(variance, 0.0)) * xi


@kernel
def second_order_discretisation(
    r: float, transition: NDArray[np.float64], factor: NDArray[np.float64]
) -> None:
    """Φ(r) and S(r) (S Sᵀ = Q(r)) of the second-order filter into 2×2 ``transition`` and
    ``factor`` (module docstring)."""
    decay = np.exp(-r)
    transition[0, 0] = decay * (1.0 - r)
    transition[0, 1] = -decay * r
    transition[1, 0] = decay * r
    transition[1, 1] = decay * (1.0 + r)
    i0 = -np.expm1(-2.0 * r) / 2.0
    i1 = exp_moment(1, r)
    i2 = exp_moment(2, r)
    covariance = np.empty((2, 2))
    covariance[0, 0] = i0 - 2.0 * i1 + i2
    covariance[0, 1] = i1 - i2
    covariance[1, 0] = i1 - i2
    covariance[1, 1] = i2
    eigenvalues, eigenvectors = np.linalg.eigh(covariance)
    for j in range(2):
        scale = np.sqrt(max(eigenvalues[j], 0.0))
        factor[0, j] = eigenvectors[0, j] * scale
        factor[1, j] = eigenvectors[1, j] * scale


@kernel
def second_order_step(x: NDArray[np.float64], r: float, xi: NDArray[np.float64]) -> None:
    """x ← Φ(r) x + S(r) ξ in place for the 2-state second-order filter (x, ξ: 2 elements)."""
    transition = np.empty((2, 2))
    factor = np.empty((2, 2))
    second_order_discretisation(r, transition, factor)
    x0 = x[0]
    x1 = x[1]
    x[0] = (transition[0, 0] * x0 + transition[0, 1] * x1) + (
        factor[0, 0] * xi[0] + factor[0, 1] * xi[1])
    x[1] = (transition[1, 0] * x0 + transition[1, 1] * x1) + (
        factor[1, 0] * xi[0] + factor[1, 1] * xi[1])


@kernel
def discretisation_rows(
    order: int, r: NDArray[np.float64], transition: NDArray[np.float64],
    factor: NDArray[np.float64],
) -> None:
    """(Φ, S) for each r[b] into (B, n, n) arrays; ``order`` 1 (n = 1) or 2 (n = 2)."""
    for b in range(r.shape[0]):
        if order == 1:
            transition[b, 0, 0] = np.exp(-r[b])
            factor[b, 0, 0] = np.sqrt(max(-np.expm1(-2.0 * r[b]) / 2.0, 0.0))
        else:
            second_order_discretisation(r[b], transition[b], factor[b])


def warm() -> None:
    """Compile for the callers' types."""
    for order in (1, 2):
        discretisation_rows(order, np.ones(1), np.empty((1, order, order)),
                            np.empty((1, order, order)))
