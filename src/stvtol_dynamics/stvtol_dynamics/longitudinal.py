"""3-DOF longitudinal rigid-body model of the ST-VTOL (docs/design.md §5).

State ``[x, z, u, w, θ, q, T_L, T_R, δ_L, δ_R]`` (NED position and inertial velocity, pitch
θ with 0 = nose horizontal, pitch rate q, actuator states). Per thrust unit i the body force is
Tᵢ(cos δᵢ, −sin δᵢ) applied l_T ahead of the CG, so in NED

    m u̇ = Σ Tᵢ cos(θ + δᵢ) + X_a + m d_u
    m ẇ = −Σ Tᵢ sin(θ + δᵢ) + m g + Z_a + m d_w
    θ̇  = q
    I_yy q̇ = l_T Σ Tᵢ sin δᵢ + M_a + I_yy d_q

which is docs/design.md §5's form with T = ΣTᵢ and δ = mean δᵢ for symmetric inputs. (X_a, Z_a, M_a)
are the φ-theory wing loads of :func:`stvtol_dynamics.aerodynamics.longitudinal_loads` (free
stream and propeller wash, Lustosa 2019), the forces rotated from body to NED; the
air-relative velocity is v − v_wind.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from stvtol_dynamics import layout as L
from stvtol_dynamics.aerodynamics import longitudinal_loads
from stvtol_dynamics.parameters import VehicleParameters
from stvtol_dynamics.propulsion import motor_thrust_rate, servo_rate
from stvtol_dynamics.xp import SCALAR, namespace

Array = NDArray[np.float64]


def longitudinal_accelerations(
    velocity_x: Array,
    velocity_z: Array,
    pitch: Array,
    pitch_rate: Array,
    thrust_left: Array,
    thrust_right: Array,
    deflection_left: Array,
    deflection_right: Array,
    wind_x: Array,
    wind_z: Array,
    p: VehicleParameters,
) -> tuple[Array, Array, Array]:
    """(u̇, ẇ, q̇) [m/s², m/s², rad/s²] of the undisturbed 3-DOF equations (no d terms).

    Scalars (one run) or arrays (a batch), see :mod:`stvtol_dynamics.xp`: the namespace is
    picked once from all inputs and handed to the load functions.
    """
    xp = namespace(velocity_x, velocity_z, pitch, pitch_rate, thrust_left, thrust_right,
                   deflection_left, deflection_right, wind_x, wind_z)
    cos_pitch, sin_pitch = xp.cos(pitch), xp.sin(pitch)
    air_x, air_z = velocity_x - wind_x, velocity_z - wind_z
    axial = cos_pitch * air_x - sin_pitch * air_z  # body u_b
    normal = sin_pitch * air_x + cos_pitch * air_z  # body w_b
    aero_x, aero_z, aero_moment = longitudinal_loads(
        axial, normal, pitch_rate, thrust_left, thrust_right, deflection_left, deflection_right,
        p, xp,
    )
    thrust_x = thrust_left * xp.cos(pitch + deflection_left) + thrust_right * xp.cos(
        pitch + deflection_right
    )
    thrust_z = -(
        thrust_left * xp.sin(pitch + deflection_left)
        + thrust_right * xp.sin(pitch + deflection_right)
    )
    force_x = thrust_x + cos_pitch * aero_x + sin_pitch * aero_z
    force_z = thrust_z - sin_pitch * aero_x + cos_pitch * aero_z
    thrust_moment = p.thrust_arm * (
        thrust_left * xp.sin(deflection_left) + thrust_right * xp.sin(deflection_right)
    )
    return (
        force_x / p.mass,
        force_z / p.mass + p.gravity,
        (thrust_moment + aero_moment) / p.inertia_yy,
    )


class LongitudinalModel:
    """The 3-DOF plant: ``derivative(state, command, wind_ned, lumped)`` on batched arrays."""

    size = L.LON_SIZE

    def __init__(self, params: VehicleParameters) -> None:
        self.params = params

    def derivative(self, state: Array, command: Array, wind: Array, lumped: Array) -> Array:
        """ẋ for state (..., 10), command (..., 4), wind NED (..., 3), lumped d (..., 3)."""
        if state.ndim == 1 and np.ndim(command) == 1 and np.ndim(wind) == 1:
            return self._single_derivative(state, command, wind, lumped)
        p = self.params
        actuators = state[..., L.LON_RIGID_SIZE :]
        u_dot, w_dot, q_dot = longitudinal_accelerations(
            state[..., L.LON_U],
            state[..., L.LON_W],
            state[..., L.LON_PITCH],
            state[..., L.LON_PITCH_RATE],
            actuators[..., L.THRUST_L],
            actuators[..., L.THRUST_R],
            actuators[..., L.DEFLECTION_L],
            actuators[..., L.DEFLECTION_R],
            wind[..., 0],
            wind[..., 2],
            p,
        )
        out = np.empty_like(state)
        out[..., L.LON_X] = state[..., L.LON_U]
        out[..., L.LON_Z] = state[..., L.LON_W]
        out[..., L.LON_U] = u_dot + lumped[..., L.D_U]
        out[..., L.LON_W] = w_dot + lumped[..., L.D_W]
        out[..., L.LON_PITCH] = state[..., L.LON_PITCH_RATE]
        out[..., L.LON_PITCH_RATE] = q_dot + lumped[..., L.D_Q]
        out[..., L.LON_RIGID_SIZE :] = actuator_derivative(actuators, command, p)
        return out

    def _single_derivative(self, state: Array, command: Array, wind: Array,
                           lumped: Array) -> Array:
        """The same equations for one run, on Python floats (see :mod:`stvtol_dynamics.xp`)."""
        p = self.params
        _, _, u, w, pitch, q, thrust_l, thrust_r, defl_l, defl_r = state.tolist()
        servo_l, servo_r, throttle_l, throttle_r = command.tolist()
        d_u, d_w, d_q = lumped.tolist()
        wind_x, _, wind_z = wind.tolist()
        u_dot, w_dot, q_dot = longitudinal_accelerations(
            u, w, pitch, q, thrust_l, thrust_r, defl_l, defl_r, wind_x, wind_z, p
        )
        return np.array([
            u, w, u_dot + d_u, w_dot + d_w, q, q_dot + d_q,
            motor_thrust_rate(thrust_l, throttle_l, p, SCALAR),
            motor_thrust_rate(thrust_r, throttle_r, p, SCALAR),
            servo_rate(defl_l, servo_l, p, SCALAR), servo_rate(defl_r, servo_r, p, SCALAR),
        ])

    @staticmethod
    def normalize(state: Array) -> Array:
        """Nothing to renormalise in the 3-DOF state."""
        return state

    @staticmethod
    def longitudinal_state(state: Array) -> Array:
        """(x, z, u, w, θ, q) of the state, shape (..., 6)."""
        return state[..., : L.LON_RIGID_SIZE]

    @staticmethod
    def actuator_state(state: Array) -> Array:
        """[T_L, T_R, δ_L, δ_R] of the state."""
        return state[..., L.LON_RIGID_SIZE :]

    def make_state(self, longitudinal: Array, actuators: Array) -> Array:
        """State from (x, z, u, w, θ, q) and actuator states."""
        return np.concatenate([np.asarray(longitudinal, float), np.asarray(actuators, float)],
                              axis=-1)


def actuator_derivative(actuators: Array, command: Array, p: VehicleParameters) -> Array:
    """[Ṫ_L, Ṫ_R, δ̇_L, δ̇_R] of the motor lags and servos for a command (..., 4).

    The command is ordered [δ_L, δ_R, σ_L, σ_R] and the actuator state [T_L, T_R, δ_L, δ_R].
    """
    return np.concatenate(
        [
            motor_thrust_rate(actuators[..., 0:2], command[..., 2:4], p),
            servo_rate(actuators[..., 2:4], command[..., 0:2], p),
        ],
        axis=-1,
    )
