"""Physical Dryden wind step of one run (MIL-F-8785C low altitude, docs/design.md §6).

Per step at altitude h and airspeed V: σ and L from :func:`low_altitude_scales_row`, the
filters of u (first order) and v, w (second order, or first order) advanced exactly by
r = max(V, V_min)·Δt/L (:mod:`.shaping`), then

    turbulence (u, v, w) = (σ_u C_u x_u, σ_v C_v x_v, σ_w C_w x_w)
    wind (NED) = W_mean·(cos χ, sin χ, 0) + u·(cos χ, sin χ, 0) + v·(−sin χ, cos χ, 0) + w·(0, 0, 1)

(χ = ψ_from + π the azimuth the mean wind blows towards). V = max(‖v_vehicle − W_mean‖,
V_min) is Taylor's frozen-turbulence speed. State of a run: x (5,) = (x_u, x_v0, x_v1,
x_w0, x_w1) (first-order v, w use x_v0, x_w0 only); noise ξ (3,) or (5,) in the draw order
u, v, w.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from stvtol_common.compiled import kernel
from stvtol_wind.kernels.mil8785c import low_altitude_scales_row
from stvtol_wind.kernels.shaping import first_order_step, second_order_step

#: Filter states per run (x_u, x_v0, x_v1, x_w0, x_w1).
STATE_SIZE = 5


class DrydenConstants(NamedTuple):
    """Settings of the step: shaping (2: v, w second order; 1: first order), W₂₀ [m/s],
    V_min [m/s], NED-origin height [m], mean wind NED [m/s], cos χ, sin χ, output matrices
    C (u: c_u; v, w: (c_vw0, c_vw1)) and the stationary factors S∞ of u (s_u) and v, w
    (row-major s_vw00 … s_vw11)."""

    vw_order: int
    wind_speed_20ft: float
    min_airspeed: float
    altitude_offset: float
    mean_north: float
    mean_east: float
    mean_down: float
    cos_chi: float
    sin_chi: float
    c_u: float
    c_vw0: float
    c_vw1: float
    s_u: float
    s_vw00: float
    s_vw01: float
    s_vw10: float
    s_vw11: float


@kernel
def dryden_start_row(c: DrydenConstants, xi: NDArray[np.float64], x: NDArray[np.float64]) -> None:
    """Stationary initial state x = S∞ ξ per filter (ξ: n_u + n_v + n_w normals)."""
    x[:] = 0.0
    x[0] = c.s_u * xi[0]
    if c.vw_order == 1:
        x[1] = c.s_vw00 * xi[1]
        x[3] = c.s_vw00 * xi[2]
    else:
        for channel in range(2):
            x0, x1 = xi[1 + 2 * channel], xi[2 + 2 * channel]
            x[1 + 2 * channel] = c.s_vw00 * x0 + c.s_vw01 * x1
            x[2 + 2 * channel] = c.s_vw10 * x0 + c.s_vw11 * x1


@kernel
def dryden_output_row(
    c: DrydenConstants, x: NDArray[np.float64], sigmas: NDArray[np.float64],
    turbulence: NDArray[np.float64], wind: NDArray[np.float64],
) -> None:
    """Turbulence (u, v, w) [m/s] = σ·C x and the NED wind [m/s] (module docstring)."""
    turbulence[0] = sigmas[0] * (c.c_u * x[0])
    if c.vw_order == 1:
        turbulence[1] = sigmas[1] * (c.c_vw0 * x[1])
        turbulence[2] = sigmas[2] * (c.c_vw0 * x[3])
    else:
        turbulence[1] = sigmas[1] * (c.c_vw0 * x[1] + c.c_vw1 * x[2])
        turbulence[2] = sigmas[2] * (c.c_vw0 * x[3] + c.c_vw1 * x[4])
    t0, t1, t2 = turbulence[0], turbulence[1], turbulence[2]
    wind[0] = c.mean_north + ((c.cos_chi * t0 + -c.sin_chi * t1) + 0.0 * t2)
    wind[1] = c.mean_east + ((c.sin_chi * t0 + c.cos_chi * t1) + 0.0 * t2)
    wind[2] = c.mean_down + ((0.0 * t0 + 0.0 * t1) + 1.0 * t2)


@kernel
def dryden_step_row(
    c: DrydenConstants, x: NDArray[np.float64], dt: float, altitude_m: float, airspeed: float,
    xi: NDArray[np.float64], sigmas: NDArray[np.float64], turbulence: NDArray[np.float64],
    wind: NDArray[np.float64],
) -> None:
    """Advance x by Δt [s] at h [m] and V [m/s] (floored to V_min) with noise ξ; write σ
    (u, v, w) [m/s], the turbulence and the NED wind (module docstring)."""
    speed = max(airspeed, c.min_airspeed)
    sigma_uv, sigma_w, length_uv, length_w, _ = low_altitude_scales_row(
        altitude_m, c.wind_speed_20ft)
    sigmas[0] = sigma_uv
    sigmas[1] = sigma_uv
    sigmas[2] = sigma_w
    distance = dt * speed
    x[0] = first_order_step(x[0], distance / length_uv, xi[0])
    if c.vw_order == 1:
        x[1] = first_order_step(x[1], distance / length_uv, xi[1])
        x[3] = first_order_step(x[3], distance / length_w, xi[2])
    else:
        second_order_step(x[1:3], distance / length_uv, xi[1:3])
        second_order_step(x[3:5], distance / length_w, xi[3:5])
    dryden_output_row(c, x, sigmas, turbulence, wind)


@kernel
def dryden_inputs_row(
    c: DrydenConstants, position: NDArray[np.float64], velocity: NDArray[np.float64]
) -> tuple[float, float]:
    """(h [m], V [m/s]) at a NED position and velocity: h = offset − z,
    V = max(‖v − W_mean‖, V_min) (NaN passes)."""
    dn = velocity[0] - c.mean_north
    de = velocity[1] - c.mean_east
    dd = velocity[2] - c.mean_down
    norm = np.sqrt((dn * dn + de * de) + dd * dd)
    speed = norm if np.isnan(norm) else max(norm, c.min_airspeed)
    return c.altitude_offset - position[2], speed


@kernel
def dryden_start_rows(c: DrydenConstants, xi: NDArray[np.float64], x: NDArray[np.float64]) -> None:
    """:func:`dryden_start_row` for each row of (B, n) ξ into (B, 5) x."""
    for b in range(x.shape[0]):
        dryden_start_row(c, xi[b], x[b])


@kernel
def dryden_output_rows(
    c: DrydenConstants, x: NDArray[np.float64], sigmas: NDArray[np.float64],
    turbulence: NDArray[np.float64], wind: NDArray[np.float64],
) -> None:
    """:func:`dryden_output_row` for each row of (B, ·) arrays."""
    for b in range(x.shape[0]):
        dryden_output_row(c, x[b], sigmas[b], turbulence[b], wind[b])


@kernel
def dryden_step_rows(
    c: DrydenConstants, x: NDArray[np.float64], dt: NDArray[np.float64],
    altitude_m: NDArray[np.float64], airspeed: NDArray[np.float64], xi: NDArray[np.float64],
    sigmas: NDArray[np.float64], turbulence: NDArray[np.float64], wind: NDArray[np.float64],
) -> None:
    """:func:`dryden_step_row` for each row b ((B,) Δt, h, V; (B, ·) arrays)."""
    for b in range(x.shape[0]):
        dryden_step_row(c, x[b], dt[b], altitude_m[b], airspeed[b], xi[b], sigmas[b],
                        turbulence[b], wind[b])


@kernel
def dryden_inputs_rows(
    c: DrydenConstants, position: NDArray[np.float64], velocity: NDArray[np.float64],
    altitude_m: NDArray[np.float64], airspeed: NDArray[np.float64],
) -> None:
    """:func:`dryden_inputs_row` for each row of (B, 3) positions and velocities."""
    for b in range(position.shape[0]):
        altitude_m[b], airspeed[b] = dryden_inputs_row(c, position[b], velocity[b])


def example_constants(vw_order: int = 2) -> DrydenConstants:
    """Constants of the types the callers pass (for :func:`warm` and tests)."""
    return DrydenConstants(int(vw_order), 5.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0,
                           1.0, 1.0, 0.0, 0.0, 1.0)


def warm() -> None:
    """Compile the rows kernels for (B, ·) float64 arrays and the constants' types."""
    c = example_constants()
    x = np.zeros((1, STATE_SIZE))
    three = np.zeros((1, 3))
    ones = np.ones(1)
    dryden_start_rows(c, np.zeros((1, STATE_SIZE)), x)
    dryden_start_rows(c, three, x)
    dryden_output_rows(c, x, three, np.empty((1, 3)), np.empty((1, 3)))
    dryden_step_rows(c, x, ones, ones, ones, np.zeros((1, STATE_SIZE)), np.empty((1, 3)),
                     np.empty((1, 3)), np.empty((1, 3)))
    dryden_step_rows(c, x, ones, ones, ones, three, np.empty((1, 3)), np.empty((1, 3)),
                     np.empty((1, 3)))
    dryden_inputs_rows(c, three, three, np.empty(1), np.empty(1))
