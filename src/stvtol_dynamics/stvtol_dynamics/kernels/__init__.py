"""The compiled kernels of the plant (:mod:`stvtol_common.compiled`): one scalar function per
equation, called by the model classes for one run and for a batch alike.

- :mod:`.constants`: :class:`VehicleConstants`, the parameters as the kernels take them;
- :mod:`.limits`: saturation;
- :mod:`.aerodynamics`: φ-theory wing loads (Lustosa 2019);
- :mod:`.propulsion`: motor lags and servos;
- :mod:`.longitudinal`: the 3-DOF equations;
- :mod:`.rotation`: quaternion attitude;
- :mod:`.six_dof`: the 6-DOF equations;
- :mod:`.nominal`: the nominal model of observers and controllers;
- :mod:`.plant`: model dispatch, RK4, ground truth, specific force, true disturbance;
- :mod:`.checks`: the checks that end a run.
"""

from __future__ import annotations

import numpy as np

from stvtol_dynamics.kernels.aerodynamics import (
    dynamic_speed,
    lateral_loads,
    longitudinal_dynamic_speed,
    longitudinal_loads,
    wash_forces,
)
from stvtol_dynamics.kernels.checks import run_check_rows
from stvtol_dynamics.kernels.constants import VehicleConstants, vehicle_constants
from stvtol_dynamics.kernels.limits import clip
from stvtol_dynamics.kernels.longitudinal import (
    longitudinal_accelerations,
    longitudinal_accelerations_rows,
    longitudinal_derivative_row,
    longitudinal_derivative_rows,
)
from stvtol_dynamics.kernels.nominal import nominal_accelerations, nominal_accelerations_rows
from stvtol_dynamics.kernels.plant import (
    SIX_DOF,
    THREE_DOF,
    derivative_rows,
    ground_truth_rows,
    longitudinal_state_rows,
    normalize_rows,
    rk4_rows,
    specific_force_rows,
    true_disturbance_rows,
)
from stvtol_dynamics.kernels.propulsion import motor_thrust_rate, servo_rate
from stvtol_dynamics.kernels.rotation import rotation_rows
from stvtol_dynamics.kernels.six_dof import six_dof_derivative_row, six_dof_derivative_rows

__all__ = [
    "SIX_DOF",
    "THREE_DOF",
    "VehicleConstants",
    "clip",
    "derivative_rows",
    "dynamic_speed",
    "ground_truth_rows",
    "lateral_loads",
    "longitudinal_accelerations",
    "longitudinal_accelerations_rows",
    "longitudinal_derivative_row",
    "longitudinal_derivative_rows",
    "longitudinal_dynamic_speed",
    "longitudinal_loads",
    "longitudinal_state_rows",
    "motor_thrust_rate",
    "nominal_accelerations",
    "nominal_accelerations_rows",
    "normalize_rows",
    "rk4_rows",
    "rotation_rows",
    "run_check_rows",
    "servo_rate",
    "six_dof_derivative_row",
    "six_dof_derivative_rows",
    "specific_force_rows",
    "true_disturbance_rows",
    "vehicle_constants",
    "warm",
    "wash_forces",
]


def warm() -> None:
    """Call every kernel once with the argument types the callers pass (Python floats and
    ints, float64 C-contiguous arrays, int64 codes), so the cached specialisations are the ones
    used."""
    from stvtol_dynamics.parameters import load_vehicle_parameters

    c = vehicle_constants(load_vehicle_parameters())
    longitudinal_accelerations(c, 0.1, 0.2, 1.5, 0.0, 1.0, 1.0, 0.01, 0.02, 0.5, 0.0)
    nominal_accelerations(c, 0.1, 0.2, 1.5, 0.0, 0.01, 0.5)
    dynamic_speed(c, 0.1, 0.0, 0.2, 0.0, 0.1, 0.0)
    longitudinal_loads(c, 0.1, 0.2, 0.0, 1.0, 1.0, 0.01, 0.02, 0.3)
    lateral_loads(c, 0.1, 0.0, 0.0, 1.0, 1.0, 0.01, 0.02, 0.3)
    longitudinal_accelerations_rows(c, np.zeros((1, 10)), np.empty((1, 3)))
    nominal_accelerations_rows(c, np.zeros((1, 6)), np.zeros((1, 2)), np.empty((1, 3)))
    rotation_rows(np.array([[0.0, 0.0, 0.0, 1.0]]), np.empty((1, 3, 3)))
    commands, vectors = np.zeros((1, 4)), np.zeros((1, 3))
    for model, size in ((THREE_DOF, 10), (SIX_DOF, 17)):
        states = np.zeros((1, size))
        if model == SIX_DOF:
            states[0, 9] = 1.0
        rates = np.empty((1, size))
        derivative_rows(model, c, states, commands, vectors, vectors, rates)
        rk4_rows(model, c, states, commands, vectors, vectors, 0.005, 5, rates, True,
                 np.empty((1, size)))
        normalize_rows(model, states)
        longitudinal_state_rows(model, states, np.empty((1, 6)))
        truth = [np.empty((1, k)) for k in (3, 4, 3, 3, 3, 6)]
        ground_truth_rows(model, states, *truth)
        specific_force_rows(model, 9.81, rates, truth[1], np.empty((1, 3)))
        true_disturbance_rows(model, c, states, rates, commands, np.empty((1, 3)))
        run_check_rows(states, truth[0], truth[1], truth[4], 5.0, True, 1.0, 0.0, 1.5, 100.0,
                       1.5, 30.0, np.empty(1, dtype=np.int64), np.empty(1))
