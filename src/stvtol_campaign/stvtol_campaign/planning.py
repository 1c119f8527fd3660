"""One campaign grid point → the run plan ``stvtol-sim`` would execute, and its batch setup.

A grid point names a scenario, the controller and observer, and parameter values
(:data:`PARAMETERS`). Each parameter is written where the graph reads it — a node's
``ros__parameters`` — so that the batch loop and a graph replay see the same numbers. Model
mismatch scales the *plant's* vehicle (mass, the three inertias, and the aerodynamic
coefficients C_L0, C_Lα, C_D0, C_mα, C_mq) against the nominal model that the observer and
controller keep (docs/design.md §5, §10); in a replay the plant gets a written vehicle file.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import yaml

from stvtol_bringup.scenario import SEED_OFFSETS, RunPlan, load_scenario, plan_run
from stvtol_campaign.nodeconfig import LoopSetup, loop_setup
from stvtol_dynamics.parameters import PARAMETER_RULES, VehicleParameters, load_vehicle_parameters

#: Campaign parameter → (node, ROS parameter, unit/meaning). ``None`` node: handled specially.
PARAMETERS: dict[str, tuple[str | None, str | None, str]] = {
    "omega_o": ("observer", "omega_o", "observer bandwidth ω_o [rad/s]"),
    "fal_delta_pitch": ("observer", "fal_delta_pitch", "LESOF δ_f of θ [rad]"),
    "fal_delta_altitude": ("observer", "fal_delta_altitude", "LESOF δ_f of z [m]"),
    "switching_pitch": ("controller", "switching_pitch", "ESMC K_θ [rad/s²]"),
    "switching_altitude": ("controller", "switching_altitude", "ESMC K_z [m/s²]"),
    "boundary_pitch": ("controller", "boundary_pitch", "ESMC ε_θ [rad/s]"),
    "boundary_altitude": ("controller", "boundary_altitude", "ESMC ε_z [m/s]"),
    "lambda_pitch": ("controller", "lambda_pitch", "ESMC λ_θ [1/s]"),
    "lambda_altitude": ("controller", "lambda_altitude", "ESMC λ_z [1/s]"),
    "mocap_position_noise_m": ("mocap_emulator", "position_noise_m", "mocap position σ [m]"),
    "mocap_attitude_noise_rad": ("mocap_emulator", "attitude_noise_rad", "mocap attitude σ [rad]"),
    "mocap_latency_ticks": ("mocap_emulator", "latency_ticks", "mocap latency [ticks of 5 ms]"),
    "mocap_rate_divisor": ("mocap_emulator", "rate_divisor", "mocap rate divisor"),
    "position_bandwidth": ("controller", "position_bandwidth",
                           "shared horizontal loop bandwidth ω_x [rad/s]"),
    "sigma_q": ("dryden", "sigma_q", "lumped Dryden d_q intensity σ_q [rad/s²]"),
    "length_q": ("dryden", "length_q", "lumped Dryden d_q scale length L_q [m]"),
    "sigma_w": ("dryden", "sigma_w", "lumped Dryden d_w intensity σ_w [m/s²]"),
    "length_w": ("dryden", "length_w", "lumped Dryden d_w scale length L_w [m]"),
    "mass_mismatch_pct": (None, None, "plant mass vs model [%]"),
    "inertia_mismatch_pct": (None, None, "plant inertias vs model [%]"),
    "aero_mismatch_pct": (None, None, "plant aero coefficients vs model [%]"),
}
#: Parameters that shorthand ``K`` and ``epsilon`` set on both channels.
ALIASES = {"K": ("switching_pitch", "switching_altitude"),
           "epsilon": ("boundary_pitch", "boundary_altitude"),
           "lesof_delta": ("fal_delta_pitch", "fal_delta_altitude")}
#: The φ-theory aerodynamic coefficients ``aero_mismatch_pct`` scales (stvtol_dynamics
#: vehicle.yaml): C_d0, C_dπ/2 (lift and drag), the static margin (pitching moment), C_mq.
AERO_KEYS = ("drag_coefficient_zero", "broadside_drag_coefficient", "static_margin",
             "pitch_damping_coefficient")
INTEGER_PARAMETERS = {"mocap_latency_ticks", "mocap_rate_divisor"}
#: Wall-clock patience [s] of a replay's lockstep waits. The observer and controller give up
#: waiting for a tick's odometry after ``odom_wait_timeout_s`` (0.2 s) of wall time and carry
#: on without it; on a starved CPU that changes the run. A replay waits instead (values only
#: depend on the lockstep inputs then).
PATIENT_WAITS = {"observer": {"odom_wait_timeout_s": 60.0, "command_wait_timeout_s": 60.0},
                 "controller": {"odom_wait_timeout_s": 60.0},
                 "plant": {"input_timeout_s": 60.0}}


def expand_aliases(point: dict[str, Any]) -> dict[str, Any]:
    """``K``, ``epsilon``, ``lesof_delta`` → their per-channel parameters."""
    out = {}
    for key, value in point.items():
        for target in ALIASES.get(key, (key,)):
            out[target] = value
    return out


def plant_vehicle(nominal: VehicleParameters, point: dict[str, Any]) -> VehicleParameters:
    """The simulated vehicle: ``nominal`` scaled by the point's mismatch percentages."""
    factors: dict[str, float] = {}
    mass = float(point.get("mass_mismatch_pct", 0.0))
    inertia = float(point.get("inertia_mismatch_pct", 0.0))
    aero = float(point.get("aero_mismatch_pct", 0.0))
    if mass:
        factors["mass"] = 1.0 + mass / 100.0
    if inertia:
        factors.update({k: 1.0 + inertia / 100.0
                        for k in ("inertia_xx", "inertia_yy", "inertia_zz")})
    if aero:
        factors.update({k: 1.0 + aero / 100.0 for k in AERO_KEYS})
    return nominal.scaled(**factors) if factors else nominal


def vehicle_yaml(params: VehicleParameters) -> str:
    """A vehicle file (``config/vehicle.yaml`` format) holding ``params``."""
    data = {key: {"value": float(getattr(params, key)), "unit": unit, "source": "assumed"}
            for key, (unit, _, _) in PARAMETER_RULES.items()}
    return yaml.safe_dump(data, sort_keys=False)


def make_plan(scenario: str | Path, controller: str, observer: str, seed: int,
              point: dict[str, Any], duration_s: float | None = None,
              output: Path | None = None, plant_vehicle_file: Path | None = None,
              patient: bool = False) -> RunPlan:
    """The graph's plan of one run of a grid point (``output``: the bag directory;
    ``patient``: the :data:`PATIENT_WAITS` for a replay)."""
    loaded = load_scenario(scenario)
    nodes = {name: dict(values) for name, values in loaded.nodes.items()}
    for key, value in expand_aliases(point).items():
        node, name, _ = PARAMETERS[key]
        if node is None:
            continue
        nodes.setdefault(node, {})[name] = int(value) if key in INTEGER_PARAMETERS else \
            float(value)
    if plant_vehicle_file is not None:
        nodes["plant"]["vehicle_file"] = str(plant_vehicle_file)
    if patient:
        for node, values in PATIENT_WAITS.items():
            if node in nodes:
                nodes[node].update(values)
    loaded = replace(loaded, nodes=nodes,
                     duration_s=float(duration_s) if duration_s else loaded.duration_s)
    out = output or Path("unused") / "bag"
    plan = plan_run(loaded, out.parent, controller, observer, int(seed), output=out)
    if "recorder" in plan.parameters:
        plan.parameters["recorder"]["output"] = str(out)
    return plan


def setup_for(scenario: str | Path, controller: str, observer: str, point: dict[str, Any],
              duration_s: float | None = None) -> LoopSetup:
    """The batch setup of a grid point (seeds are given to the loop, not here)."""
    plan = make_plan(scenario, controller, observer, 0, point, duration_s)
    vehicle_files = {plan.parameters[n].get("vehicle_file", "")
                     for n in ("observer", "controller") if n in plan.parameters}
    if len(vehicle_files) > 1:
        raise ValueError("observer and controller use different vehicle files")
    nominal = load_vehicle_parameters(next(iter(vehicle_files), "") or None)
    plant_file = plan.parameters["plant"].get("vehicle_file", "")
    base = load_vehicle_parameters(plant_file) if plant_file else nominal
    return loop_setup(plan.parameters, plant_vehicle(base, expand_aliases(point)), nominal,
                      SEED_OFFSETS)
