"""The checks that end a run, per row (kernel; see ``stvtol_dynamics.simulator``).

For each row the first failing check, in this order, and the value involved:

    NON_FINITE  a state entry is NaN or ±inf                      (value 0)
    GROUND      NED z ≥ ground_z                                  (value z [m])
    WIND_WALL   n·p − x ≥ 0 past the wall plane (when there is one) (value n·p − x [m])
    VOLUME      ‖p‖ > max_distance                                 (value ‖p‖ [m])
    TILT        arccos(−(R e_x)_z) > max_tilt (nose from vertical)  (value the tilt [rad])
    BODY_RATE   max |ω_i| > max_rate                               (value max |ω_i| [rad/s])
"""

from __future__ import annotations

import math

from stvtol_common.compiled import kernel
from stvtol_dynamics.kernels.constants import Array, IntArray
from stvtol_dynamics.kernels.limits import clip

NONE, NON_FINITE, GROUND, WIND_WALL, VOLUME, TILT, BODY_RATE = range(7)


@kernel
def run_check_rows(
    states: Array,
    positions: Array,
    quaternions: Array,
    body_rates: Array,
    ground_z: float,
    has_wall: bool,
    wall_north: float,
    wall_east: float,
    wall_x: float,
    max_distance: float,
    max_tilt: float,
    max_rate: float,
    codes: IntArray,
    values: Array,
) -> None:
    """The first failing check of each row into ``codes`` (B,) int64 and its value into
    ``values`` (B,) (module docstring); ``(wall_north, wall_east)`` is the wall's outward unit
    normal, ``wall_x`` its distance from the origin [m]."""
    for b in range(states.shape[0]):
        codes[b] = NONE
        values[b] = 0.0
        finite = True
        for value in states[b]:
            if not math.isfinite(value):
                finite = False
        if not finite:
            codes[b] = NON_FINITE
            continue
        north, east, down = positions[b, 0], positions[b, 1], positions[b, 2]
        if down >= ground_z:
            codes[b], values[b] = GROUND, down
            continue
        if has_wall:
            past = north * wall_north + east * wall_east - wall_x
            if past >= 0.0:
                codes[b], values[b] = WIND_WALL, past
                continue
        distance = math.sqrt(north * north + east * east + down * down)
        if distance > max_distance:
            codes[b], values[b] = VOLUME, distance
            continue
        x, y, z, w = quaternions[b, 0], quaternions[b, 1], quaternions[b, 2], quaternions[b, 3]
        tilt = math.acos(clip(-2.0 * (x * z - w * y), -1.0, 1.0))
        if tilt > max_tilt:
            codes[b], values[b] = TILT, tilt
            continue
        rate = max(abs(body_rates[b, 0]), abs(body_rates[b, 1]), abs(body_rates[b, 2]))
        if rate > max_rate:
            codes[b], values[b] = BODY_RATE, rate
