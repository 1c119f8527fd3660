"""Critically damped second-order reference prefilter (docs/design.md §8):
r̈ = ω²(s − r) − 2ω ṙ, integrated exactly over Δt with the input held,
(r, ṙ) ← Φ (r, ṙ) + Γ s with Φ = expm(AΔt), Γ from the augmented exponential."""

from __future__ import annotations

from stvtol_common.compiled import kernel
from stvtol_control.rows import Array


@kernel
def prefilter_row(phi: Array, gamma: Array, omega: float, state: Array,
                  target: float) -> tuple[float, float, float]:
    """One channel: ``phi`` (4,) row-major Φ, ``gamma`` (2,), ``omega`` [rad/s]; ``state``
    (r, ṙ) advanced in place toward ``target``; returns (r, ṙ, r̈) at the new instant."""
    r, rate = state[0], state[1]
    new_r = phi[0] * r + phi[1] * rate + gamma[0] * target
    new_rate = phi[2] * r + phi[3] * rate + gamma[1] * target
    state[0] = new_r
    state[1] = new_rate
    return new_r, new_rate, omega ** 2 * (target - new_r) - 2.0 * omega * new_rate


@kernel
def prefilter_rows(phi: Array, gamma: Array, omega: Array, state: Array, target: Array,
                   out: Array) -> None:
    """:func:`prefilter_row` for each of N channels: ``phi`` (N, 4), ``gamma`` (N, 2),
    ``omega`` (N,), ``state`` (N, 2) in place, ``target`` (N,) → ``out`` (N, 3) = (r, ṙ, r̈)."""
    for n in range(state.shape[0]):
        out[n, 0], out[n, 1], out[n, 2] = prefilter_row(phi[n], gamma[n], omega[n], state[n],
                                                        target[n])
