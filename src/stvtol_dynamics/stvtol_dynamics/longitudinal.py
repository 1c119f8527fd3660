"""3-DOF longitudinal rigid-body model of the ST-VTOL (docs/design.md §5).

State ``[x, z, u, w, θ, q, T_L, T_R, δ_L, δ_R]`` (NED position and inertial velocity, pitch
θ with 0 = nose horizontal, pitch rate q, actuator states). The equations are the compiled
kernels of :mod:`stvtol_dynamics.kernels.longitudinal` (docstrings there); this module holds
the model class the simulator, the integrator and the linearisation use, and an array
wrapper of the accelerations.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_dynamics import kernels as K
from stvtol_dynamics import layout as L
from stvtol_dynamics import model as plant_model
from stvtol_dynamics.parameters import VehicleParameters

Array = NDArray[np.float64]


def longitudinal_accelerations(
    velocity_x: ArrayLike,
    velocity_z: ArrayLike,
    pitch: ArrayLike,
    pitch_rate: ArrayLike,
    thrust_left: ArrayLike,
    thrust_right: ArrayLike,
    deflection_left: ArrayLike,
    deflection_right: ArrayLike,
    wind_x: ArrayLike,
    wind_z: ArrayLike,
    p: VehicleParameters,
) -> tuple[Array, Array, Array]:
    """(u̇, ẇ, q̇) [m/s², m/s², rad/s²] of the undisturbed 3-DOF equations (no d terms), for
    inputs of any broadcast shape (numpy scalars for scalar inputs):
    :func:`stvtol_dynamics.kernels.longitudinal_accelerations` on each element."""
    values = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in (
        velocity_x, velocity_z, pitch, pitch_rate, thrust_left, thrust_right, deflection_left,
        deflection_right, wind_x, wind_z)))
    shape = values[0].shape
    inputs = np.stack(values, axis=-1).reshape(-1, 10)
    out = np.empty((inputs.shape[0], 3))
    K.longitudinal_accelerations_rows(K.vehicle_constants(p), inputs, out)
    out = out.reshape(shape + (3,))
    return out[..., 0][()], out[..., 1][()], out[..., 2][()]


class LongitudinalModel:
    """The 3-DOF plant: ``derivative(state, command, wind_ned, lumped)`` for one run or a
    batch (the same rows kernel)."""

    size = L.LON_SIZE
    kind = K.THREE_DOF

    def __init__(self, params: VehicleParameters) -> None:
        self.params = params
        self.constants = K.vehicle_constants(params)

    def derivative(self, state: ArrayLike, command: ArrayLike, wind: ArrayLike,
                   lumped: ArrayLike) -> Array:
        """ẋ for state (..., 10), command (..., 4), wind NED (..., 3), lumped d (..., 3)."""
        return plant_model.derivative(self, state, command, wind, lumped)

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

    def make_state(self, longitudinal: ArrayLike, actuators: ArrayLike) -> Array:
        """State from (x, z, u, w, θ, q) and actuator states."""
        return np.concatenate([np.asarray(longitudinal, float), np.asarray(actuators, float)],
                              axis=-1)
