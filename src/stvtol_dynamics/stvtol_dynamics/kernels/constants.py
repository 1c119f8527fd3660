"""The vehicle parameters as the kernels take them: a NamedTuple of floats (Numba-typable).

:func:`vehicle_constants` turns a validated :class:`VehicleParameters` into
:class:`VehicleConstants`, including the derived quantities the equations use (φ-theory's
wash factor ½S_wet/S_p, the aerodynamic-centre offset Δr = −h c̄, Q/T). Build it once per
parameter object (the model classes cache it) and pass it to every kernel.
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from stvtol_dynamics.parameters import VehicleParameters

#: What the kernels take for arrays: float64 (and int64 codes), C-contiguous.
Array = NDArray[np.float64]
IntArray = NDArray[np.int64]


class VehicleConstants(NamedTuple):
    """Every :class:`VehicleParameters` quantity the kernels use, SI units (float)."""

    mass: float  # m [kg]
    inertia_xx: float  # I_xx [kg·m²]
    inertia_yy: float  # I_yy [kg·m²]
    inertia_zz: float  # I_zz [kg·m²]
    gravity: float  # g [m/s²]
    air_density: float  # ρ [kg/m³]
    max_thrust_per_unit: float  # T_max [N]
    motor_time_constant: float  # τ_m [s]
    thrust_arm: float  # l_T [m]
    propeller_lateral_arm: float  # y_p [m]
    servo_max_deflection: float  # δ_max [rad]
    servo_max_rate: float  # δ̇_max [rad/s]
    servo_time_constant: float  # τ_s [s]
    wing_area: float  # S [m²]
    mean_chord: float  # c̄ [m]
    wing_span: float  # b [m]
    drag_coefficient_zero: float  # C_d0
    broadside_drag_coefficient: float  # C_dπ/2
    side_force_coefficient: float  # C_y0
    pitch_damping_coefficient: float  # φ_q
    roll_damping_coefficient: float  # φ_p
    yaw_damping_coefficient: float  # φ_r
    rotational_speed_weight: float  # μ
    torque_per_thrust: float  # Q/T = C_Q D / C_T [m]
    wash_factor: float  # ½ S_wet/S_p (0 in vacuum)
    aerodynamic_centre_offset: float  # Δr = −h c̄ [m]


@lru_cache(maxsize=64)
def vehicle_constants(params: VehicleParameters) -> VehicleConstants:
    """The :class:`VehicleConstants` of ``params`` (plain floats; cached per distinct
    parameter set — :class:`VehicleParameters` is frozen and hashable)."""
    return VehicleConstants(*(float(getattr(params, name)) for name in VehicleConstants._fields))
