"""Horizontal position loop shared by SSMC and PID (docs/design.md §8):

    e_x = x_r − x,  e_u = u_r − u,
    θ_d = θ₀ − sat((k_x e_x + k_u e_u + k_i ∫e_x) / g, tilt_limit)

with conditional integration (∫e_x frozen while the tilt is saturated in the direction of the
error). The lateral y loop is the same kernel with θ₀ = 0.
"""

from __future__ import annotations

from typing import NamedTuple

from stvtol_common.compiled import kernel
from stvtol_control.kernels.scalar import clip, sign
from stvtol_control.rows import Array


class PositionConstants(NamedTuple):
    """k_x [1/s²], k_u [1/s], k_i [1/s³], tilt limit [rad], g [m/s²], θ₀ [rad]."""

    k_x: float
    k_u: float
    k_i: float
    tilt_limit: float
    gravity: float
    hover_pitch: float


@kernel
def position_loop_row(c: PositionConstants, x: float, u: float, x_ref: float, u_ref: float,
                      dt: float, integrate: int, integral: float) -> tuple[float, float, float]:
    """One row: (θ_d [rad], saturated 1/0, new ∫e_x [m·s]) for position x [m], velocity
    u [m/s] and their references; ∫e_x grows by e_x·Δt when ``integrate`` ≠ 0 unless the
    tilt is saturated in the error's direction."""
    e_x = x_ref - x
    e_u = u_ref - u
    raw = (c.k_x * e_x + c.k_u * e_u + c.k_i * integral) / c.gravity
    tilt = clip(raw, -c.tilt_limit, c.tilt_limit)
    saturated = tilt != raw
    if integrate != 0:
        pushing = saturated and sign(e_x) == sign(raw)
        integral = integral + (0.0 if pushing else e_x * dt)
    return c.hover_pitch - tilt, 1.0 if saturated else 0.0, integral


@kernel
def position_loop_rows(c: PositionConstants, x: Array, u: Array, x_ref: Array, u_ref: Array,
                       dt: float, integrate: int, integral: Array, out: Array,
                       saturated: Array) -> None:
    """:func:`position_loop_row` over (B,) arrays: θ_d into ``out``, flags into ``saturated``,
    ∫e_x updated in place."""
    for b in range(x.shape[0]):
        out[b], saturated[b], integral[b] = position_loop_row(
            c, x[b], u[b], x_ref[b], u_ref[b], dt, integrate, integral[b])
