"""The channel model of observers and controllers on the nominal accelerations
(docs/design.md §7, §8; :mod:`stvtol_control.model` describes the two splits).

Channels x₁ = (θ, z), x₂ = (q, w), a = (q̇, ẇ), u = (δ, σ_T). The plant equations are
``stvtol_dynamics.kernels.nominal_accelerations``; these kernels evaluate them about the
split points and difference them centrally with the nominal model's fixed steps:

* a(x, u) and the observers' split f(x) = a(x, u₀), b(x, u) = a(x, u) − a(x, u₀);
* J₁ = ∂f/∂(θ, z), J₂ = ∂f/∂(q, w) at (x, u₀): (f(x + hₖeₖ) − f(x − hₖeₖ)) / 2hₖ on θ, q, w
  (∂f/∂z ≡ 0: no altitude term, the z column is exactly 0);
* B = ∂a/∂u at (x, u_B), the same central differences in δ and σ_T.

A full state row is (x, z, u, w, θ, q) NED [m, m, m/s, m/s, rad, rad/s].
"""

from __future__ import annotations

from typing import NamedTuple

from stvtol_common.compiled import kernel
from stvtol_control.rows import Array
from stvtol_dynamics.kernels import VehicleConstants, nominal_accelerations


class ChannelConstants(NamedTuple):
    """The vehicle, the split point u₀ and the difference steps of the channel model."""

    vehicle: VehicleConstants
    reference_deflection: float  # δ₀ [rad]
    reference_throttle: float  # σ₀
    pitch_step: float  # h_θ [rad]
    rate_step: float  # h_q [rad/s]
    w_step: float  # h_w [m/s]
    deflection_step: float  # h_δ [rad]
    throttle_step: float  # h_σ
    interior_deflection: float  # δ_max − margin [rad]
    interior_margin: float  # margin kept from σ_T ∈ [0, 1]


@kernel
def channel_accelerations(c: ChannelConstants, velocity_x: float, velocity_z: float, pitch: float,
                          pitch_rate: float, deflection: float,
                          throttle: float) -> tuple[float, float]:
    """a = (q̇ [rad/s²], ẇ [m/s²]) of the nominal model at (u, w, θ, q) and (δ, σ_T)."""
    _, w_dot, q_dot = nominal_accelerations(c.vehicle, velocity_x, velocity_z, pitch,
                                            pitch_rate, deflection, throttle)
    return q_dot, w_dot


@kernel
def accelerations_rows(c: ChannelConstants, state: Array, inputs: Array, out: Array) -> None:
    """a(x, u) for each row: ``state`` (N, 6), ``inputs`` (N, 2) → ``out`` (N, 2)."""
    for n in range(state.shape[0]):
        x = state[n]
        out[n, 0], out[n, 1] = channel_accelerations(c, x[2], x[3], x[4], x[5],
                                                     inputs[n, 0], inputs[n, 1])


@kernel
def split_row(c: ChannelConstants, velocity_x: float, velocity_z: float, pitch: float,
              pitch_rate: float, deflection: float,
              throttle: float) -> tuple[float, float, float, float]:
    """(f_q, f_w, b_q, b_w): f = a(x, u₀), b = a(x, u) − a(x, u₀) (the observers' split)."""
    a_q, a_w = channel_accelerations(c, velocity_x, velocity_z, pitch, pitch_rate, deflection,
                                     throttle)
    f_q, f_w = channel_accelerations(c, velocity_x, velocity_z, pitch, pitch_rate,
                                     c.reference_deflection, c.reference_throttle)
    return f_q, f_w, a_q - f_q, a_w - f_w


@kernel
def split_rows(c: ChannelConstants, state: Array, inputs: Array, f: Array, b: Array) -> None:
    """:func:`split_row` for each row: (N, 6), (N, 2) → f (N, 2), b (N, 2)."""
    for n in range(state.shape[0]):
        x = state[n]
        f[n, 0], f[n, 1], b[n, 0], b[n, 1] = split_row(c, x[2], x[3], x[4], x[5],
                                                       inputs[n, 0], inputs[n, 1])


@kernel
def f_and_jacobians_row(c: ChannelConstants, velocity_x: float, velocity_z: float, pitch: float,
                        pitch_rate: float, f: Array, j1: Array, j2: Array) -> None:
    """f = a(x, u₀) into ``f`` (2,), J₁ = ∂f/∂(θ, z) into ``j1`` (4,, row-major, z column 0),
    J₂ = ∂f/∂(q, w) into ``j2`` (4,) by central differences (rows q̇, ẇ)."""
    d0, s0 = c.reference_deflection, c.reference_throttle
    f[0], f[1] = channel_accelerations(c, velocity_x, velocity_z, pitch, pitch_rate, d0, s0)
    h = c.pitch_step
    p_q, p_w = channel_accelerations(c, velocity_x, velocity_z, pitch + h, pitch_rate, d0, s0)
    m_q, m_w = channel_accelerations(c, velocity_x, velocity_z, pitch - h, pitch_rate, d0, s0)
    j1[0], j1[1] = (p_q - m_q) / (2.0 * h), 0.0
    j1[2], j1[3] = (p_w - m_w) / (2.0 * h), 0.0
    h = c.rate_step
    p_q, p_w = channel_accelerations(c, velocity_x, velocity_z, pitch, pitch_rate + h, d0, s0)
    m_q, m_w = channel_accelerations(c, velocity_x, velocity_z, pitch, pitch_rate - h, d0, s0)
    j2[0], j2[2] = (p_q - m_q) / (2.0 * h), (p_w - m_w) / (2.0 * h)
    h = c.w_step
    p_q, p_w = channel_accelerations(c, velocity_x, velocity_z + h, pitch, pitch_rate, d0, s0)
    m_q, m_w = channel_accelerations(c, velocity_x, velocity_z - h, pitch, pitch_rate, d0, s0)
    j2[1], j2[3] = (p_q - m_q) / (2.0 * h), (p_w - m_w) / (2.0 * h)


@kernel
def f_and_jacobians_rows(c: ChannelConstants, state: Array, f: Array, j1: Array, j2: Array) -> None:
    """:func:`f_and_jacobians_row` for each row: (N, 6) → (N, 2), (N, 4), (N, 4)."""
    for n in range(state.shape[0]):
        x = state[n]
        f_and_jacobians_row(c, x[2], x[3], x[4], x[5], f[n], j1[n], j2[n])


@kernel
def input_matrix_row(c: ChannelConstants, velocity_x: float, velocity_z: float, pitch: float,
                     pitch_rate: float, deflection: float,
                     throttle: float) -> tuple[float, float, float, float]:
    """B = ∂(q̇, ẇ)/∂(δ, σ_T) at (x, u) by central differences: (B₀₀, B₀₁, B₁₀, B₁₁), rows
    (q̇, ẇ), columns (δ, σ_T) [rad/s² per rad, per throttle; m/s² likewise]."""
    h = c.deflection_step
    p_q, p_w = channel_accelerations(c, velocity_x, velocity_z, pitch, pitch_rate,
                                     deflection + h, throttle)
    m_q, m_w = channel_accelerations(c, velocity_x, velocity_z, pitch, pitch_rate,
                                     deflection - h, throttle)
    b00, b10 = (p_q - m_q) / (2.0 * h), (p_w - m_w) / (2.0 * h)
    h = c.throttle_step
    p_q, p_w = channel_accelerations(c, velocity_x, velocity_z, pitch, pitch_rate, deflection,
                                     throttle + h)
    m_q, m_w = channel_accelerations(c, velocity_x, velocity_z, pitch, pitch_rate, deflection,
                                     throttle - h)
    return b00, (p_q - m_q) / (2.0 * h), b10, (p_w - m_w) / (2.0 * h)


@kernel
def accelerations_and_input_matrix_rows(c: ChannelConstants, state: Array, inputs: Array,
                                        matrix_inputs: Array, a: Array, b: Array) -> None:
    """a(x, u) into ``a`` (N, 2) and B(x, u_B) into ``b`` (N, 4) for each row of ``state``
    (N, 6), ``inputs`` u (N, 2) and ``matrix_inputs`` u_B (N, 2)."""
    for n in range(state.shape[0]):
        x = state[n]
        a[n, 0], a[n, 1] = channel_accelerations(c, x[2], x[3], x[4], x[5], inputs[n, 0],
                                                 inputs[n, 1])
        b[n, 0], b[n, 1], b[n, 2], b[n, 3] = input_matrix_row(
            c, x[2], x[3], x[4], x[5], matrix_inputs[n, 0], matrix_inputs[n, 1])


@kernel
def interior_input(c: ChannelConstants, deflection: float, throttle: float) -> tuple[float, float]:
    """(δ, σ_T) pulled ``interior_margin`` inside the actuator box (NaN passes): the nominal
    model clips its inputs, so a central difference at a limit would see half the slope."""
    limit = c.interior_deflection
    margin = c.interior_margin
    if deflection < -limit:
        deflection = -limit
    elif deflection > limit:
        deflection = limit
    if throttle < margin:
        throttle = margin
    elif throttle > 1.0 - margin:
        throttle = 1.0 - margin
    return deflection, throttle


@kernel
def interior_input_rows(c: ChannelConstants, inputs: Array, out: Array) -> None:
    """:func:`interior_input` for each row of (N, 2)."""
    for n in range(inputs.shape[0]):
        out[n, 0], out[n, 1] = interior_input(c, inputs[n, 0], inputs[n, 1])
