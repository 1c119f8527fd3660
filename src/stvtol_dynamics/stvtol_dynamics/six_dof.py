"""6-DOF rigid-body model of the ST-VTOL with quaternion attitude (docs/design.md §5).

State ``[p_NED (3), v_NED (3), q_xyzw (4) body FRD → NED, ω_body = (p, q, r) (3),
T_L, T_R, δ_L, δ_R]``. Thrust unit i sits at r_i = (l_T, ∓y_p, 0) (left at −y) and pushes
F_i = T_i(cos δ_i, 0, −sin δ_i); its propeller's reaction torque is ∓Q_i along the thrust axis
(counter-rotating pair: left +, right −, so it cancels for symmetric inputs). Equations:

    ṗ = v
    m v̇ = R(q)(F_thrust + F_aero) + m g e_z + m (d_u, 0, d_w)
    q̇_xyzw = ½ q ⊗ (ω, 0)
    I ω̇ = Σ r_i × F_i + Σ τ_Q,i + M_aero − ω × Iω + I_yy (0, d_q, 0)

The aerodynamics are φ-theory's full wrench (:mod:`stvtol_dynamics.aerodynamics`, Lustosa
2019): the x–z rows through the same function as the 3-DOF model
(:mod:`stvtol_dynamics.longitudinal`) with the 6-DOF η = √(‖v‖² + μ‖Bω‖²), the side force,
roll and yaw rows through :func:`~stvtol_dynamics.aerodynamics.lateral_loads`. For zero
sideslip, p = r = 0 and equal units the lateral rows vanish and η is the longitudinal one, so
for symmetric inputs and no lateral wind the model reduces to the 3-DOF one (a test checks
the derivatives agree to round-off and trajectories to 1e-9).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from stvtol_dynamics import layout as L
from stvtol_dynamics.aerodynamics import dynamic_speed, lateral_loads, longitudinal_loads
from stvtol_dynamics.longitudinal import actuator_derivative
from stvtol_dynamics.parameters import VehicleParameters
from stvtol_dynamics.propulsion import propeller_torque

Array = NDArray[np.float64]


def rotation_matrices(quaternion_xyzw: Array) -> Array:
    """Body → NED rotation matrices (..., 3, 3) of unit quaternions (x, y, z, w) (..., 4).

    The closed form R = (w² − |v|²)I + 2vvᵀ + 2w[v]ₓ, written out element-wise because it is
    on the integrator's hot path; a test checks it against ``scipy.spatial.transform``.
    """
    x, y, z, w = (quaternion_xyzw[..., i] for i in range(4))
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz, wx, wy, wz = x * y, x * z, y * z, w * x, w * y, w * z
    out = np.empty(quaternion_xyzw.shape[:-1] + (3, 3))
    out[..., 0, 0] = 1 - 2 * (yy + zz)
    out[..., 0, 1] = 2 * (xy - wz)
    out[..., 0, 2] = 2 * (xz + wy)
    out[..., 1, 0] = 2 * (xy + wz)
    out[..., 1, 1] = 1 - 2 * (xx + zz)
    out[..., 1, 2] = 2 * (yz - wx)
    out[..., 2, 0] = 2 * (xz - wy)
    out[..., 2, 1] = 2 * (yz + wx)
    out[..., 2, 2] = 1 - 2 * (xx + yy)
    return out


def cross(a: Array, b: Array) -> Array:
    """a × b on the last axis (numpy.cross is ~20 µs per call on one 3-vector)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def quaternion_rate(quaternion_xyzw: Array, body_rates: Array) -> Array:
    """q̇ = ½ q ⊗ (ω, 0) for body rates ω (Hamilton product, scalar-last storage)."""
    x, y, z, w = (quaternion_xyzw[..., i] for i in range(4))
    p, q, r = (0.5 * body_rates[..., i] for i in range(3))
    out = np.empty(np.broadcast_shapes(quaternion_xyzw.shape, body_rates.shape[:-1] + (4,)))
    out[..., 0] = w * p + y * r - z * q
    out[..., 1] = w * q + z * p - x * r
    out[..., 2] = w * r + x * q - y * p
    out[..., 3] = -x * p - y * q - z * r
    return out


class SixDofModel:
    """The 6-DOF plant: ``derivative(state, command, wind_ned, lumped)`` on batched arrays."""

    size = L.SIX_SIZE

    def __init__(self, params: VehicleParameters) -> None:
        self.params = params
        self.inertia = np.diag([params.inertia_xx, params.inertia_yy, params.inertia_zz])
        self.inverse_inertia = np.linalg.inv(self.inertia)

    def derivative(self, state: Array, command: Array, wind: Array, lumped: Array) -> Array:
        """ẋ for state (..., 17), command (..., 4), wind NED (..., 3), lumped d (..., 3)."""
        p = self.params
        velocity = state[..., L.SIX_VELOCITY]
        quaternion = state[..., L.SIX_QUATERNION]
        rates = state[..., L.SIX_RATES]
        actuators = state[..., L.SIX_RIGID_SIZE :]
        thrust_l, thrust_r = actuators[..., L.THRUST_L], actuators[..., L.THRUST_R]
        defl_l, defl_r = actuators[..., L.DEFLECTION_L], actuators[..., L.DEFLECTION_R]

        rotation = rotation_matrices(quaternion)
        air_body = ((velocity - wind)[..., None, :] @ rotation)[..., 0, :]  # Rᵀ(v − v_w)
        axial, side, normal = air_body[..., 0], air_body[..., 1], air_body[..., 2]
        roll_rate, pitch_rate, yaw_rate = rates[..., 0], rates[..., 1], rates[..., 2]
        eta = dynamic_speed(axial, side, normal, roll_rate, pitch_rate, yaw_rate, p)
        aero_x, aero_z, pitch_moment = longitudinal_loads(
            axial, normal, pitch_rate, thrust_l, thrust_r, defl_l, defl_r, p, eta=eta
        )
        side_force, roll_moment, yaw_moment = lateral_loads(
            side, roll_rate, yaw_rate, thrust_l, thrust_r, defl_l, defl_r, eta, p
        )

        # Thrust: forces, lever-arm moments and propeller reaction torques, in body axes.
        cos_l, sin_l, cos_r, sin_r = np.cos(defl_l), np.sin(defl_l), np.cos(defl_r), np.sin(defl_r)
        force_body = np.empty(state.shape[:-1] + (3,))
        force_body[..., 0] = thrust_l * cos_l + thrust_r * cos_r + aero_x
        force_body[..., 1] = side_force
        force_body[..., 2] = aero_z - (thrust_l * sin_l + thrust_r * sin_r)
        arm, lever = p.propeller_lateral_arm, p.thrust_arm
        torque_l, torque_r = propeller_torque(thrust_l, p), propeller_torque(thrust_r, p)
        moment_body = np.empty(state.shape[:-1] + (3,))
        moment_body[..., 0] = (
            arm * (thrust_l * sin_l - thrust_r * sin_r)
            - (torque_l * cos_l - torque_r * cos_r)
            + roll_moment
        )
        moment_body[..., 1] = lever * (thrust_l * sin_l + thrust_r * sin_r) + pitch_moment
        moment_body[..., 2] = (
            arm * (thrust_l * cos_l - thrust_r * cos_r)
            + (torque_l * sin_l - torque_r * sin_r)
            + yaw_moment
        )

        acceleration = (rotation @ force_body[..., None])[..., 0] / p.mass
        acceleration[..., 0] += lumped[..., L.D_U]
        acceleration[..., 2] += p.gravity + lumped[..., L.D_W]
        angular_momentum = rates @ self.inertia
        angular_acceleration = (moment_body - cross(rates, angular_momentum)) @ (
            self.inverse_inertia
        )
        angular_acceleration[..., 1] += lumped[..., L.D_Q]

        out = np.empty_like(state)
        out[..., L.SIX_POSITION] = velocity
        out[..., L.SIX_VELOCITY] = acceleration
        out[..., L.SIX_QUATERNION] = quaternion_rate(quaternion, rates)
        out[..., L.SIX_RATES] = angular_acceleration
        out[..., L.SIX_RIGID_SIZE :] = actuator_derivative(actuators, command, p)
        return out

    @staticmethod
    def normalize(state: Array) -> Array:
        """Renormalise the attitude quaternion (after each integration substep)."""
        quaternion = state[..., L.SIX_QUATERNION]
        state[..., L.SIX_QUATERNION] = quaternion / np.linalg.norm(quaternion, axis=-1,
                                                                    keepdims=True)
        return state

    @staticmethod
    def longitudinal_state(state: Array) -> Array:
        """(x, z, u, w, θ, q) projected from the 6-DOF state (θ from the nose direction)."""
        rotation = rotation_matrices(state[..., L.SIX_QUATERNION])
        nose = rotation[..., :, 0]
        pitch = np.arctan2(-nose[..., 2], nose[..., 0])
        return np.stack(
            [
                state[..., 0],
                state[..., 2],
                state[..., 3],
                state[..., 5],
                pitch,
                state[..., 11],
            ],
            axis=-1,
        )

    @staticmethod
    def actuator_state(state: Array) -> Array:
        """[T_L, T_R, δ_L, δ_R] of the state."""
        return state[..., L.SIX_RIGID_SIZE :]

    def make_state(self, longitudinal: Array, actuators: Array) -> Array:
        """6-DOF state of a longitudinal (x, z, u, w, θ, q) state: y = v = p = r = 0."""
        lon = np.asarray(longitudinal, dtype=float)
        zeros = np.zeros(lon.shape[:-1])
        half = 0.5 * lon[..., L.LON_PITCH]
        rigid = np.stack(
            [
                lon[..., L.LON_X], zeros, lon[..., L.LON_Z],
                lon[..., L.LON_U], zeros, lon[..., L.LON_W],
                zeros, np.sin(half), zeros, np.cos(half),
                zeros, lon[..., L.LON_PITCH_RATE], zeros,
            ],
            axis=-1,
        )
        return np.concatenate([rigid, np.asarray(actuators, dtype=float)], axis=-1)
