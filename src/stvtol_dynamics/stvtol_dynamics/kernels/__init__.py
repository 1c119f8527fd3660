"""The compiled kernels of the plant (:mod:`stvtol_common.compiled`): one scalar function per
equation, called by the model classes for one run and for a batch alike.

- :mod:`.constants`: :class:`VehicleConstants`, the parameters as the kernels take them;
- :mod:`.aerodynamics`: φ-theory wing loads (Lustosa 2019);
- :mod:`.longitudinal`: the 3-DOF accelerations;
- :mod:`.nominal`: the nominal model of observers and controllers.
"""

from __future__ import annotations

from stvtol_dynamics.kernels.aerodynamics import (
    dynamic_speed,
    lateral_loads,
    longitudinal_dynamic_speed,
    longitudinal_loads,
    wash_forces,
)
from stvtol_dynamics.kernels.constants import VehicleConstants, vehicle_constants
from stvtol_dynamics.kernels.longitudinal import longitudinal_accelerations
from stvtol_dynamics.kernels.nominal import clip, nominal_accelerations

__all__ = [
    "VehicleConstants",
    "clip",
    "dynamic_speed",
    "lateral_loads",
    "longitudinal_accelerations",
    "longitudinal_dynamic_speed",
    "longitudinal_loads",
    "nominal_accelerations",
    "vehicle_constants",
    "warm",
    "wash_forces",
]


def warm() -> None:
    """Call every kernel once with the argument types the callers pass (floats, float64
    C-contiguous arrays, int64), so the cached specialisations are the ones used."""
    from stvtol_dynamics.parameters import load_vehicle_parameters

    c = vehicle_constants(load_vehicle_parameters())
    longitudinal_accelerations(c, 0.1, 0.2, 1.5, 0.0, 1.0, 1.0, 0.01, 0.02, 0.5, 0.0)
    nominal_accelerations(c, 0.1, 0.2, 1.5, 0.0, 0.01, 0.5)
    dynamic_speed(c, 0.1, 0.0, 0.2, 0.0, 0.1, 0.0)
    lateral_loads(c, 0.1, 0.0, 0.0, 1.0, 1.0, 0.01, 0.02, 0.3)
