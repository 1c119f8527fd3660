"""6-DOF rigid-body model of the ST-VTOL with quaternion attitude (docs/design.md §5).

State ``[p_NED (3), v_NED (3), q_xyzw (4) body FRD → NED, ω_body = (p, q, r) (3),
T_L, T_R, δ_L, δ_R]``. The equations are the compiled kernels of
:mod:`stvtol_dynamics.kernels.six_dof` (docstrings there); for symmetric inputs and no lateral
wind the model reduces to the 3-DOF one (a test checks the derivatives agree to round-off and
trajectories to 1e-9).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_dynamics import kernels as K
from stvtol_dynamics import layout as L
from stvtol_dynamics import model as plant_model
from stvtol_dynamics.parameters import VehicleParameters
from stvtol_dynamics.rows import as_rows

Array = NDArray[np.float64]


def rotation_matrices(quaternion_xyzw: ArrayLike) -> Array:
    """Body → NED rotation matrices (..., 3, 3) of unit quaternions (x, y, z, w) (..., 4)
    (:func:`stvtol_dynamics.kernels.rotation_rows`)."""
    lead, (quaternions,) = as_rows((quaternion_xyzw, 4))
    out = np.empty((quaternions.shape[0], 3, 3))
    K.rotation_rows(quaternions, out)
    return out.reshape(lead + (3, 3))


class SixDofModel:
    """The 6-DOF plant: ``derivative(state, command, wind_ned, lumped)`` for one run or a
    batch (the same rows kernel)."""

    size = L.SIX_SIZE
    kind = K.SIX_DOF

    def __init__(self, params: VehicleParameters) -> None:
        self.params = params
        self.constants = K.vehicle_constants(params)

    def derivative(self, state: ArrayLike, command: ArrayLike, wind: ArrayLike,
                   lumped: ArrayLike) -> Array:
        """ẋ for state (..., 17), command (..., 4), wind NED (..., 3), lumped d (..., 3)."""
        return plant_model.derivative(self, state, command, wind, lumped)

    def normalize(self, state: Array) -> Array:
        """Renormalise the attitude quaternion (in place for a C-contiguous float64 state)."""
        return plant_model.normalize(self, state)

    def longitudinal_state(self, state: ArrayLike) -> Array:
        """(x, z, u, w, θ, q) projected from the 6-DOF state (θ from the nose direction)."""
        return plant_model.longitudinal_state(self, state)

    @staticmethod
    def actuator_state(state: Array) -> Array:
        """[T_L, T_R, δ_L, δ_R] of the state."""
        return state[..., L.SIX_RIGID_SIZE :]

    def make_state(self, longitudinal: ArrayLike, actuators: ArrayLike) -> Array:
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
