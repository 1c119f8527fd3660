"""Critically damped second-order reference prefilter (docs/design.md §8):
r̈ = ω²(s − r) − 2ω ṙ, integrated exactly over Δt with the input held,
(r, ṙ) ← Φ (r, ṙ) + Γ s with Φ = expm(AΔt), Γ from the augmented exponential."""

from __future__ import annotations

from stvtol_common.compiled import kernel
from stvtol_control.rows import Array


@kernel
def prefilter_rows(phi: Array, gamma: Array, omega: Array, state: Array, target: Array,
                   out: Array) -> None:
    """Each of N channels: ``phi`` (N, 4) row-major Φ, ``gamma`` (N, 2), ``omega`` (N,)
    [rad/s], ``state`` (N, 2) = (r, ṙ) advanced in place toward ``target`` (N,);
    ``out`` (N, 3) = (r, ṙ, r̈) at the new instant."""
    for n in range(state.shape[0]):
        r, rate = state[n, 0], state[n, 1]
        new_r = phi[n, 0] * r + phi[n, 1] * rate + gamma[n, 0] * target[n]
        new_rate = phi[n, 2] * r + phi[n, 3] * rate + gamma[n, 1] * target[n]
        state[n, 0] = new_r
        state[n, 1] = new_rate
        out[n, 0] = new_r
        out[n, 1] = new_rate
        out[n, 2] = omega[n] ** 2 * (target[n] - new_r) - 2.0 * omega[n] * new_rate
