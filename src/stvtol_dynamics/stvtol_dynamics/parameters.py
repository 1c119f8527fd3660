"""Vehicle parameters (docs/design.md §5), loaded from ``config/vehicle.yaml`` and validated.

Each YAML entry is ``{value, unit, source}`` with ``source`` ∈ {paper, Lustosa 2019, assumed}
("paper": the ST-VTOL study; "Lustosa 2019": the φ-theory aerodynamic model, see
:mod:`stvtol_dynamics.kernels.aerodynamics`; "assumed": chosen here, reasons in the README).
Loading refuses unknown and missing keys, a unit other than the expected one, non-finite values
and values outside the physical range below, with a message naming the key, the value and the range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cached_property
from pathlib import Path
from typing import Any

import yaml

from stvtol_common.resources import package_file

#: key → (unit, minimum, maximum) — closed ranges of physically sensible values.
PARAMETER_RULES: dict[str, tuple[str, float, float]] = {
    "mass": ("kg", 0.01, 100.0),
    "inertia_xx": ("kg*m^2", 1e-6, 10.0),
    "inertia_yy": ("kg*m^2", 1e-6, 10.0),
    "inertia_zz": ("kg*m^2", 1e-6, 10.0),
    "gravity": ("m/s^2", 0.0, 30.0),
    "air_density": ("kg/m^3", 0.0, 2.0),
    "propeller_diameter": ("m", 0.01, 2.0),
    "max_thrust_per_unit": ("N", 0.01, 1000.0),
    "thrust_coefficient": ("1", 1e-4, 1.0),
    "torque_coefficient": ("1", 0.0, 1.0),
    "motor_time_constant": ("s", 1e-3, 2.0),
    "thrust_arm": ("m", 0.0, 2.0),
    "propeller_lateral_arm": ("m", 0.0, 2.0),
    "servo_max_deflection": ("rad", 0.0, 1.5),
    "servo_max_rate": ("rad/s", 0.01, 100.0),
    "servo_time_constant": ("s", 1e-3, 2.0),
    "wing_area": ("m^2", 1e-4, 10.0),
    "mean_chord": ("m", 1e-3, 5.0),
    "wing_span": ("m", 1e-3, 20.0),
    "drag_coefficient_zero": ("1", 0.0, 2.0),
    "broadside_drag_coefficient": ("1", 0.1, 8.0),
    "side_force_coefficient": ("1", 0.0, 2.0),
    "static_margin": ("1", -0.5, 0.5),
    "pitch_damping_coefficient": ("1", 0.0, 10.0),
    "roll_damping_coefficient": ("1", 0.0, 10.0),
    "yaw_damping_coefficient": ("1", 0.0, 10.0),
    "rotational_speed_weight": ("1", 0.0, 1.0),
}

SOURCES = ("paper", "Lustosa 2019", "assumed")


class VehicleParameterError(ValueError):
    """A vehicle parameter file is malformed; the message names file, key, value and rule."""


@dataclass(frozen=True)
class VehicleParameters:
    """Physical parameters of the ST-VTOL (SI units; see ``config/vehicle.yaml``).

    The derived quantities (disk area, wash factor, …) are ``cached_property``: computed once
    per (frozen) instance, since the physics reads them in every derivative evaluation.
    """

    mass: float
    inertia_xx: float
    inertia_yy: float
    inertia_zz: float
    gravity: float
    air_density: float
    propeller_diameter: float
    max_thrust_per_unit: float
    thrust_coefficient: float
    torque_coefficient: float
    motor_time_constant: float
    thrust_arm: float
    propeller_lateral_arm: float
    servo_max_deflection: float
    servo_max_rate: float
    servo_time_constant: float
    wing_area: float
    mean_chord: float
    wing_span: float
    drag_coefficient_zero: float
    broadside_drag_coefficient: float
    side_force_coefficient: float
    static_margin: float
    pitch_damping_coefficient: float
    roll_damping_coefficient: float
    yaw_damping_coefficient: float
    rotational_speed_weight: float

    @cached_property
    def propeller_disk_area(self) -> float:
        """S_p = π D² / 4 [m²]."""
        return math.pi * self.propeller_diameter**2 / 4.0

    @cached_property
    def torque_per_thrust(self) -> float:
        """Q/T = C_Q·D / C_T [m] (from T = C_T ρ n² D⁴ and Q = C_Q ρ n² D⁵)."""
        return self.torque_coefficient * self.propeller_diameter / self.thrust_coefficient

    @cached_property
    def washed_area_per_unit(self) -> float:
        """S_wet: wing area in one propeller's slipstream, D·c̄ capped at S/2 [m²]."""
        return min(self.propeller_diameter * self.mean_chord, 0.5 * self.wing_area)

    @cached_property
    def wash_factor(self) -> float:
        """½ S_wet/S_p of φ-theory's propeller–wing interaction term (Lustosa 2019); 0 in
        vacuum (no air, no slipstream)."""
        if self.air_density == 0.0:
            return 0.0
        return 0.5 * self.washed_area_per_unit / self.propeller_disk_area

    @cached_property
    def aerodynamic_centre_offset(self) -> float:
        """Δr = −h·c̄ [m]: body-x position of the aerodynamic centre relative to the CG
        (negative: behind the CG, statically stable for h > 0)."""
        return -self.static_margin * self.mean_chord

    @property
    def hover_throttle(self) -> float:
        """Throttle that balances the weight with vertical thrust and no aero, m·g/(2 T_max)."""
        return self.mass * self.gravity / (2.0 * self.max_thrust_per_unit)

    def scaled(self, **factors: float) -> VehicleParameters:
        """A copy with the named parameters multiplied by the given factors (model mismatch)."""
        unknown = set(factors) - set(PARAMETER_RULES)
        if unknown:
            raise VehicleParameterError(f"cannot scale unknown parameters {sorted(unknown)}")
        return replace(self, **{key: getattr(self, key) * f for key, f in factors.items()})


def _validate_entry(key: str, entry: Any, origin: str) -> float:
    unit, minimum, maximum = PARAMETER_RULES[key]
    if not isinstance(entry, dict) or set(entry) != {"value", "unit", "source"}:
        raise VehicleParameterError(
            f"{origin}: '{key}' must be a mapping with exactly value, unit, source; got {entry!r}"
        )
    value = entry["value"]
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise VehicleParameterError(f"{origin}: '{key}' value {value!r} is not a number")
    value = float(value)
    if not math.isfinite(value) or not minimum <= value <= maximum:
        raise VehicleParameterError(
            f"{origin}: '{key}' = {value} is outside the allowed range "
            f"[{minimum}, {maximum}] {unit}"
        )
    if str(entry["unit"]) != unit:
        raise VehicleParameterError(
            f"{origin}: '{key}' has unit '{entry['unit']}', expected '{unit}'"
        )
    if entry["source"] not in SOURCES:
        raise VehicleParameterError(
            f"{origin}: '{key}' source {entry['source']!r} must be one of {list(SOURCES)}"
        )
    return value


def parameters_from_mapping(data: Any, origin: str = "<mapping>") -> VehicleParameters:
    """Validate a ``{key: {value, unit, source}}`` mapping and build the parameters."""
    if not isinstance(data, dict):
        raise VehicleParameterError(f"{origin}: expected a mapping of parameters, got {data!r}")
    unknown = sorted(set(data) - set(PARAMETER_RULES))
    if unknown:
        raise VehicleParameterError(f"{origin}: unknown parameter(s) {unknown}")
    missing = sorted(set(PARAMETER_RULES) - set(data))
    if missing:
        raise VehicleParameterError(f"{origin}: missing parameter(s) {missing}")
    values = {key: _validate_entry(key, data[key], origin) for key in PARAMETER_RULES}
    return VehicleParameters(**values)


def default_vehicle_file() -> Path:
    """``config/vehicle.yaml``: from the ament index when installed, else beside the sources."""
    return package_file("stvtol_dynamics", "config/vehicle.yaml",
                        Path(__file__).resolve().parent.parent)


def load_vehicle_parameters(path: str | Path | None = None) -> VehicleParameters:
    """Load and validate a vehicle file (default: :func:`default_vehicle_file`)."""
    file = Path(path) if path else default_vehicle_file()
    try:
        text = file.read_text()
    except OSError as error:
        raise VehicleParameterError(f"cannot read vehicle file {file}: {error}") from error
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise VehicleParameterError(f"{file}: not valid YAML: {error}") from error
    return parameters_from_mapping(data, str(file))
