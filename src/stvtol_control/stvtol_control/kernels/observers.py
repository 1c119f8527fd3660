"""LESO, LESOF and SCFO updates on the two longitudinal channels (docs/design.md §7).

One update at tick k (period Δt, forward Euler, then correction with the newest y_k), per
channel c ∈ {θ, z}, with b = b(x̂, u) of the observers' split (:mod:`.model`):

    predict   x̄₁ = x̂₁ + Δt x̂₂
              x̄₂ = x̂₂ + Δt (x̂₃ + b)
              x̄₃ = x̂₃ + Δt [J₁(x̂) x̂₂ + J₂(x̂)(x̂₃ + b) + x̂₄]     (SCFO; LESO/LESOF: x̂₃)
              x̄₄ = x̂₄
    correct   e = y_k − x̄₁;  x̂_i = x̄_i + Δt·g_i(e)

g_i(e) = β_i e (LESO, SCFO) or β₁e, β₂ fal(e, ½, δ_f), β₃ fal(e, ¼, δ_f) (LESOF, Han's fal).
A row whose y has a NaN only predicts (e = 0). A row not yet started starts at its first finite
y: x̂₁ = y, x̂₂ = the measured rates (0 if absent or not finite), x̂₃ = −b(x̂, u), x̂₄ = 0, the
actuator model at rest at u. With the actuator model the command passes the nominal lag model
and b uses the mean actuator state over the period; the published d̂ adds the lag term
a(x̂, u_a) − a(x̂, u_cmd) back.

Row layout: z (2·order,) with z[2i + c] = x̂_{i+1} of channel c; J₁, J₂ (4,) row-major.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from stvtol_common.compiled import kernel
from stvtol_control.kernels.actuators import ActuatorConstants, actuator_row
from stvtol_control.kernels.model import (
    ChannelConstants,
    channel_accelerations,
    f_and_jacobians_row,
    split_row,
)
from stvtol_control.rows import Array, IntArray

#: Observer kinds as the kernels number them.
LESO, LESOF, SCFO = 0, 1, 2


class ObserverConstants(NamedTuple):
    """The settings of one observer: kind (:data:`LESO`, :data:`LESOF`, :data:`SCFO`), order
    (3 or 4), the SCFO switches (1/0), the actuator model switch, LESOF's δ_f (θ [rad], z [m])
    and the actuator lag model."""

    kind: int
    order: int
    use_jacobians: int
    use_rate_state: int
    actuator_model: int
    fal_delta_pitch: float
    fal_delta_altitude: float
    actuators: ActuatorConstants


@kernel
def fal(error: float, alpha: float, delta: float) -> float:
    """Han's fal: e/δ^(1−α) for |e| ≤ δ, |e|^α sgn(e) otherwise (docs/design.md §7)."""
    magnitude = abs(error)
    if magnitude <= delta:
        return error / delta ** (1.0 - alpha)
    if error > 0.0:
        return magnitude ** alpha
    if error < 0.0:
        return -magnitude ** alpha
    return error * magnitude ** alpha  # NaN (or 0)


@kernel
def refresh_row(m: ChannelConstants, uses_jacobians: int, z: Array, horizontal: Array, f: Array,
                j1: Array, j2: Array) -> None:
    """f(x̂) = a(x̂, u₀) (and J₁, J₂ when ``uses_jacobians`` ≠ 0) at the estimate."""
    if uses_jacobians != 0:
        f_and_jacobians_row(m, horizontal[1], z[3], z[0], z[2], f, j1, j2)
    else:
        f[0], f[1] = channel_accelerations(m, horizontal[1], z[3], z[0], z[2],
                                           m.reference_deflection, m.reference_throttle)


@kernel
def refresh_rows(m: ChannelConstants, uses_jacobians: int, z: Array, horizontal: Array, f: Array,
                 j1: Array, j2: Array) -> None:
    """:func:`refresh_row` for each row."""
    for b in range(z.shape[0]):
        refresh_row(m, uses_jacobians, z[b], horizontal[b], f[b], j1[b], j2[b])


@kernel
def observer_row(m: ChannelConstants, o: ObserverConstants, gains: Array, dt: float, y: Array,
                 command: Array, rates: Array, z: Array, horizontal: Array, f: Array, j1: Array,
                 j2: Array, started: IntArray, actuators: Array, lag: Array,
                 last_error: Array) -> None:
    """One update of one row (module docstring), in place. ``gains`` (2, 4) per channel
    (β₁..β₄, zero-padded), ``y`` (θ [rad], z [m]) NaN = no measurement, ``command`` (δ [rad],
    σ_T), ``rates`` (q [rad/s], w [m/s]) for the start, ``started`` (1,) int 1/0."""
    order = o.order
    uses_jacobians = o.kind == SCFO and o.use_jacobians != 0
    if o.actuator_model != 0:
        start_d, start_s = actuators[0], actuators[1]
        actuator_row(o.actuators, command, actuators)
        effective_d = 0.5 * (start_d + actuators[0])
        effective_s = 0.5 * (start_s + actuators[1])
    else:
        effective_d, effective_s = command[0], command[1]
    _, _, b_q, b_w = split_row(m, horizontal[1], z[3], z[0], z[2], effective_d, effective_s)
    b_in = (b_q, b_w)
    predicted = np.zeros(8)
    for c in range(2):
        total = z[4 + c] + b_in[c]
        rate3 = 0.0
        if o.kind == SCFO:
            if o.use_rate_state != 0:
                rate3 = z[6 + c]
            if o.use_jacobians != 0:
                rate3 += j1[2 * c] * z[2] + j1[2 * c + 1] * z[3]
                rate3 += j2[2 * c] * (z[4] + b_in[0]) + j2[2 * c + 1] * (z[5] + b_in[1])
        predicted[c] = z[c] + dt * z[2 + c]
        predicted[2 + c] = z[2 + c] + dt * total
        predicted[4 + c] = z[4 + c] + dt * rate3
        if order == 4:
            predicted[6 + c] = z[6 + c] + dt * 0.0
    e0 = y[0] - predicted[0]
    e1 = y[1] - predicted[1]
    measured = math.isfinite(e0) and math.isfinite(e1)
    if not measured:
        e0 = 0.0
        e1 = 0.0
    errors = (e0, e1)
    deltas = (o.fal_delta_pitch, o.fal_delta_altitude)
    for c in range(2):
        e = errors[c]
        for i in range(order):
            if o.kind == LESOF and i == 1:
                g = gains[c, 1] * fal(e, 0.5, deltas[c])
            elif o.kind == LESOF and i == 2:
                g = gains[c, 2] * fal(e, 0.25, deltas[c])
            elif o.kind == SCFO and i == 3 and o.use_rate_state == 0:
                g = 0.0
            else:
                g = gains[c, i] * e
            z[2 * i + c] = predicted[2 * i + c] + dt * g
    last_error[0], last_error[1] = e0, e1
    if started[0] == 0 and measured:
        q0 = rates[0] if math.isfinite(rates[0]) else 0.0
        w0 = rates[1] if math.isfinite(rates[1]) else 0.0
        _, _, hold_q, hold_w = split_row(m, horizontal[1], w0, y[0], q0, command[0], command[1])
        for k in range(2 * order):
            z[k] = 0.0
        z[0], z[1], z[2], z[3], z[4], z[5] = y[0], y[1], q0, w0, -hold_q, -hold_w
        last_error[0], last_error[1] = 0.0, 0.0
        actuators[0], actuators[1] = command[0], command[1]
        started[0] = 1
    refresh_row(m, 1 if uses_jacobians else 0, z, horizontal, f, j1, j2)
    if o.actuator_model != 0:
        a_q, a_w = channel_accelerations(m, horizontal[1], z[3], z[0], z[2], actuators[0],
                                         actuators[1])
        c_q, c_w = channel_accelerations(m, horizontal[1], z[3], z[0], z[2], command[0],
                                         command[1])
        lag[0], lag[1] = a_q - c_q, a_w - c_w


@kernel
def observer_rows(m: ChannelConstants, o: ObserverConstants, gains: Array, dt: float, y: Array,
                  command: Array, rates: Array, z: Array, horizontal: Array, f: Array, j1: Array,
                  j2: Array, started: IntArray, actuators: Array, lag: Array,
                  last_error: Array) -> None:
    """:func:`observer_row` for each row of (B, ·) arrays (``started`` (B, 1))."""
    for b in range(z.shape[0]):
        observer_row(m, o, gains, dt, y[b], command[b], rates[b], z[b], horizontal[b], f[b],
                     j1[b], j2[b], started[b], actuators[b], lag[b], last_error[b])
