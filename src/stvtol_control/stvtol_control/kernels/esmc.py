"""Equivalent sliding-mode control on (θ, q, z, w) (docs/design.md §8).

With e₁ = x̂₁ − x₁ᵣ, e₂ = x̂₂ − x₂ᵣ and s = λ∘e₁ + e₂, one Newton step on the nominal model
about the modelled actuator state u_a (the previous command u_p when there is no actuator
model), B = ∂a/∂u(x̂, u_a) (diagonal part only with ``diagonal`` ≠ 0):

    f = a(x̂, u_p) − B u_a,   u = B⁻¹(−f − λ∘e₂ + ẋ₂ᵣ − K∘tanh(s/ε) − d̂)

so ṡ = −K∘tanh(s/ε) + (d − d̂) on the nominal model. The kernel also returns det B and the
2-norm condition number of B, which the Python layer checks (the kernel never raises).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from stvtol_common.compiled import kernel
from stvtol_control.kernels.model import (
    ChannelConstants,
    channel_accelerations,
    input_matrix_row,
    interior_input,
)
from stvtol_control.rows import Array


class EsmcConstants(NamedTuple):
    """λ [1/s], K [rad/s², m/s²], ε [rad/s, m/s] per channel (θ, z); ``diagonal`` 1: invert
    diag(B) only, 0: the full B."""

    lam_pitch: float
    lam_altitude: float
    switching_pitch: float
    switching_altitude: float
    boundary_pitch: float
    boundary_altitude: float
    diagonal: int


@kernel
def condition_number(b00: float, b01: float, b10: float, b11: float) -> tuple[float, float]:
    """(det B, cond₂ B) of a 2×2 matrix: σ_max/σ_min = (‖B‖²_F + √(‖B‖⁴_F − 4 det²))/(2|det|);
    inf when B is singular or not finite."""
    det = b00 * b11 - b01 * b10
    if not (math.isfinite(b00) and math.isfinite(b01) and math.isfinite(b10)
            and math.isfinite(b11)):
        return det, math.inf
    if det == 0.0:
        return det, math.inf
    frobenius = b00 * b00 + b01 * b01 + b10 * b10 + b11 * b11
    gap = frobenius * frobenius - 4.0 * det * det
    return det, (frobenius + math.sqrt(max(gap, 0.0))) / (2.0 * abs(det))


@kernel
def esmc_row(m: ChannelConstants, g: EsmcConstants, estimate: Array, disturbance: Array,
             x1_ref: Array, x2_ref: Array, x2_ref_rate: Array, previous: Array, horizontal: Array,
             actuator_state: Array, u: Array, s: Array, check: Array) -> None:
    """One row: ``u`` = (δ [rad], σ_T) before saturation, ``s`` the sliding variable
    (rad/s, m/s), ``check`` = (det B, cond B). ``estimate`` (θ̂, ẑ, q̂, ŵ), references
    x₁ᵣ, x₂ᵣ, ẋ₂ᵣ, ``previous`` u_p, ``horizontal`` (x, u), ``actuator_state`` u_a."""
    p_d, p_s = interior_input(m, previous[0], previous[1])
    a_d, a_s = interior_input(m, actuator_state[0], actuator_state[1])
    velocity_x, pitch, velocity_z, pitch_rate = horizontal[1], estimate[0], estimate[3], estimate[2]
    acc_q, acc_w = channel_accelerations(m, velocity_x, velocity_z, pitch, pitch_rate, p_d, p_s)
    b00, b01, b10, b11 = input_matrix_row(m, velocity_x, velocity_z, pitch, pitch_rate, a_d,
                                          a_s)
    if g.diagonal != 0:
        b01 = b01 * 0.0
        b10 = b10 * 0.0
    check[0], check[1] = condition_number(b00, b01, b10, b11)
    lam = (g.lam_pitch, g.lam_altitude)
    switching = (g.switching_pitch, g.switching_altitude)
    boundary = (g.boundary_pitch, g.boundary_altitude)
    f = (acc_q - (b00 * a_d + b01 * a_s), acc_w - (b10 * a_d + b11 * a_s))
    demand_0 = demand_1 = 0.0
    for k in range(2):
        e1 = estimate[k] - x1_ref[k]
        e2 = estimate[2 + k] - x2_ref[k]
        s[k] = lam[k] * e1 + e2
        value = (-f[k] - lam[k] * e2 + x2_ref_rate[k]
                 - switching[k] * math.tanh(s[k] / boundary[k]) - disturbance[k])
        if k == 0:
            demand_0 = value
        else:
            demand_1 = value
    if b01 == 0.0 and b10 == 0.0:
        u[0] = demand_0 / b00
        u[1] = demand_1 / b11
    else:
        det = b00 * b11 - b01 * b10
        u[0] = (demand_0 * b11 - b01 * demand_1) / det
        u[1] = (b00 * demand_1 - b10 * demand_0) / det


@kernel
def esmc_rows(m: ChannelConstants, g: EsmcConstants, estimate: Array, disturbance: Array,
              x1_ref: Array, x2_ref: Array, x2_ref_rate: Array, previous: Array, horizontal: Array,
              actuator_state: Array, u: Array, s: Array, check: Array) -> None:
    """:func:`esmc_row` for each row of (B, ·) arrays."""
    for b in range(estimate.shape[0]):
        esmc_row(m, g, estimate[b], disturbance[b], x1_ref[b], x2_ref[b], x2_ref_rate[b],
                 previous[b], horizontal[b], actuator_state[b], u[b], s[b], check[b])
