"""Two-channel PID with derivative on the measurement and conditional integration
(docs/design.md §8), per channel c ∈ {θ, z}:

    v_c = k_p e + k_i ∫e dt + k_d (ṙ − ẏ),  e = r − y,   u_c = u₀,c + v_c / b_c

Anti-windup: while the channel's last output was saturated and sign(e·b) equals the direction
it was cut in, ∫e does not grow.
"""

from __future__ import annotations

from typing import NamedTuple

from stvtol_common.compiled import kernel
from stvtol_control.kernels.scalar import sign
from stvtol_control.rows import Array, IntArray


class PidConstants(NamedTuple):
    """k_p [1/s²], k_i [1/s³], k_d [1/s] per channel (θ, z) and the trim input u₀ (δ, σ_T)."""

    kp_pitch: float
    kp_altitude: float
    ki_pitch: float
    ki_altitude: float
    kd_pitch: float
    kd_altitude: float
    trim_deflection: float
    trim_throttle: float


@kernel
def pid_row(c: PidConstants, y: Array, rate: Array, ref: Array, ref_rate: Array, gain: Array,
            dt: float, integrate: int, integral: Array, last_saturated: IntArray,
            last_direction: Array, out: Array) -> None:
    """One row: ``out`` = u = (δ, σ_T) before saturation; updates ``integral`` (∫e [rad·s,
    m·s]) when ``integrate`` ≠ 0. ``gain`` = (B₀₀, B₁₁) at (x, u_p); ``last_saturated`` (1/0)
    and ``last_direction`` (sign of unsaturated − saturated) from the last allocation."""
    kp = (c.kp_pitch, c.kp_altitude)
    ki = (c.ki_pitch, c.ki_altitude)
    kd = (c.kd_pitch, c.kd_altitude)
    trim = (c.trim_deflection, c.trim_throttle)
    for k in range(2):
        error = ref[k] - y[k]
        if integrate != 0:
            pushing = last_saturated[k] != 0 and sign(error * gain[k]) == last_direction[k]
            integral[k] = integral[k] + (0.0 if pushing else error * dt)
        demand = kp[k] * error + ki[k] * integral[k] + kd[k] * (ref_rate[k] - rate[k])
        out[k] = trim[k] + demand / gain[k]


@kernel
def pid_rows(c: PidConstants, y: Array, rate: Array, ref: Array, ref_rate: Array, gain: Array,
             dt: float, integrate: int, integral: Array, last_saturated: IntArray,
             last_direction: Array, out: Array) -> None:
    """:func:`pid_row` for each row of (B, 2) arrays."""
    for b in range(y.shape[0]):
        pid_row(c, y[b], rate[b], ref[b], ref_rate[b], gain[b], dt, integrate, integral[b],
                last_saturated[b], last_direction[b], out[b])


@kernel
def note_saturation_rows(unsaturated: Array, saturated: Array, last_saturated: IntArray,
                         last_direction: Array) -> None:
    """What the allocation did to the PID's last output (B, 2): cut (1/0) and the sign of
    unsaturated − saturated (anti-windup)."""
    for b in range(unsaturated.shape[0]):
        for k in range(2):
            last_saturated[b, k] = 1 if unsaturated[b, k] != saturated[b, k] else 0
            last_direction[b, k] = sign(unsaturated[b, k] - saturated[b, k])
