"""From a run plan's node parameters to the core objects the nodes would build (docs/design.md §2).

A batch run of seed s must be the graph run of seed s, so the batch loop does not invent its
own settings: it takes the ``RunPlan`` that ``stvtol-sim`` would run (every node's
``ros__parameters``, seeds already offset per random source by
:data:`stvtol_bringup.scenario.SEED_OFFSETS`), fills in each node's declared defaults (the
nodes' own ``ParamSpec`` tables, so a default changed in a node changes the batch too) and
constructs the cores with the same arguments as the node constructors. Importing the node
modules only reads their parameter tables; nothing here starts ROS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from stvtol_control import controller_node, observer_node, setpoint_node
from stvtol_control.controller import ControllerConfig
from stvtol_control.observers import ObserverConfig
from stvtol_control.setpoints import Setpoint, load_waypoints
from stvtol_control.tick_gate import OdomSchedule
from stvtol_dynamics import plant_node
from stvtol_dynamics.imu import ImuNoise
from stvtol_dynamics.parameters import VehicleParameters
from stvtol_dynamics.simulator import SafetyLimits, WindWall
from stvtol_mocap_bridge import bridge_node, emulator_node
from stvtol_mocap_bridge.emulator_core import EmulatorConfig, dropout_windows_from_flat
from stvtol_mocap_bridge.pose_estimator import EstimatorConfig
from stvtol_wind import dryden_node, fawg_node
from stvtol_wind.dryden_wind import DrydenWindParameters
from stvtol_wind.fawg_generator import FanArraySettings
from stvtol_wind.fawg_geometry import FanArrayGeometry
from stvtol_wind.lumped import LumpedDrydenParameters

#: Each modelled node's parameter table (name → ParamSpec tuple).
NODE_SPECS = {
    "plant": plant_node.PARAMETERS,
    "fawg": fawg_node.SPECS,
    "dryden": dryden_node.SPECS,
    "mocap_emulator": emulator_node.EMULATOR_PARAMS,
    "bridge": bridge_node.BRIDGE_PARAMS,
    "observer": observer_node.PARAMETERS,
    "controller": controller_node.PARAMETERS,
    "setpoint": setpoint_node.PARAMETERS,
}
#: Nodes a batch run needs (the recorder and player have no effect on the closed loop).
REQUIRED_NODES = ("plant", "mocap_emulator", "bridge", "controller", "setpoint")

FAWG_TOPIC = fawg_node.WIND_TOPIC
DRYDEN_VELOCITY_TOPIC = dryden_node.VELOCITY_TOPIC
DRYDEN_LUMPED_TOPIC = dryden_node.LUMPED_TOPIC


class BatchSetupError(ValueError):
    """The plan uses a feature the batch loop does not model; the message says which."""


def node_values(parameters: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Every modelled node's full parameter values: declared defaults, then the plan's."""
    values = {}
    for node, specs in NODE_SPECS.items():
        if node not in parameters:
            continue
        merged = {spec.name: spec.default for spec in specs}
        merged.update({k: v for k, v in parameters[node].items() if k != "use_sim_time"})
        values[node] = merged
    return values


@dataclass(frozen=True)
class WindSource:
    """One wind input of the plant: ``kind`` fawg | dryden | lumped, its node's values."""

    kind: str
    values: dict[str, Any]
    seed_offset: int


@dataclass(frozen=True)
class LoopSetup:
    """Everything a batch run needs, resolved from one plan (picklable; no seeds inside).

    ``plant_params`` is the simulated vehicle, ``model_params`` the nominal model of the
    observer and controller (they differ under a mismatch, docs/design.md §10 robustness sweeps).
    ``seed_offsets`` maps a random source to its offset from the run seed.
    """

    control_rate_hz: float
    duration_s: float
    physics_substeps: int
    plant_model: str
    plant_params: VehicleParameters
    model_params: VehicleParameters
    limits: SafetyLimits
    initial_position: tuple[float, float, float]
    initial_attitude: str
    imu: ImuNoise
    max_wind_speed: float
    max_lumped_disturbance: float
    winds: tuple[WindSource, ...]
    emulator: EmulatorConfig
    estimator: EstimatorConfig
    pose_output: str
    observer_kind: str | None
    observer: ObserverConfig | None
    observer_schedule: OdomSchedule
    observer_odom_timeout_s: float
    controller: ControllerConfig
    #: How the controller node feeds the roll/yaw hold: ``six_dof`` (gyro rates, lateral
    #: position and target) or ``never`` (3-DOF).
    lateral_inputs: str
    controller_schedule: OdomSchedule
    controller_odom_timeout_s: float
    initial_setpoint: tuple[float, float, float]
    setpoint: Setpoint
    seed_offsets: dict[str, int] = field(default_factory=dict)

    @property
    def n_ticks(self) -> int:
        """Ticks of a full run (the plant's ``duration_s``·rate)."""
        return round(self.duration_s * self.control_rate_hz)


def _odom_schedule(values: dict[str, Any]) -> OdomSchedule:
    return OdomSchedule(int(values["odom_divisor"]), int(values["odom_latency_ticks"]))


def loop_setup(parameters: dict[str, dict[str, Any]], plant_params: VehicleParameters,
               model_params: VehicleParameters, seed_offsets: dict[str, int]) -> LoopSetup:
    """Resolve a plan's node parameters (``RunPlan.parameters``) into a :class:`LoopSetup`.

    Raises :class:`BatchSetupError` for graphs the batch loop cannot reproduce (a missing
    node, real-time mode, the filtered-pose bridge output, a wind topic nobody publishes).
    """
    missing = [node for node in REQUIRED_NODES if node not in parameters]
    if missing:
        raise BatchSetupError(f"the batch loop needs the node(s) {missing} in the scenario")
    v = node_values(parameters)
    plant = v["plant"]
    if plant["mode"] != "lockstep":
        raise BatchSetupError("the batch loop reproduces lockstep runs only (plant mode)")
    rate = float(plant["control_rate_hz"])
    ratio = float(plant["physics_rate_hz"]) / rate
    if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
        raise BatchSetupError(f"physics_rate_hz {plant['physics_rate_hz']} is not an integer "
                              f"multiple of control_rate_hz {rate}")
    winds = []
    velocity_topics = [t for t in plant["wind_velocity_topics"] if t]
    lumped_topics = [t for t in plant["wind_lumped_topics"] if t]
    for topic in velocity_topics:
        if topic == FAWG_TOPIC and "fawg" in v:
            winds.append(WindSource("fawg", v["fawg"], seed_offsets.get("fawg", 0)))
        elif (topic == DRYDEN_VELOCITY_TOPIC and "dryden" in v
              and v["dryden"]["mode"] == "velocity"):
            winds.append(WindSource("dryden", v["dryden"], seed_offsets.get("dryden", 0)))
        else:
            raise BatchSetupError(f"plant wind topic {topic} has no modelled publisher")
    for topic in lumped_topics:
        if topic == DRYDEN_LUMPED_TOPIC and "dryden" in v and v["dryden"]["mode"] == "lumped":
            winds.append(WindSource("lumped", v["dryden"], seed_offsets.get("dryden", 0)))
        else:
            raise BatchSetupError(f"plant lumped topic {topic} has no modelled publisher")
    emulator = v["mocap_emulator"]
    bridge = v["bridge"]
    if bridge["pose_output"] != "measured":
        raise BatchSetupError("the batch loop models the bridge's measured pose output only")
    if bridge["mocap_frame"] != emulator["mocap_frame"]:
        raise BatchSetupError("bridge and mocap_emulator use different mocap frames")
    observer = v.get("observer")
    controller = v["controller"]
    setpoint = v["setpoint"]
    if controller["law"] == "esmc" and observer is None:
        raise BatchSetupError("law esmc needs an observer node")
    if controller["law"] == "pid" and controller["pid_vertical_rate"] == "observer" \
            and observer is None:
        raise BatchSetupError("law pid with pid_vertical_rate observer needs an observer node")
    if not controller["wait_for_setpoint"]:
        raise BatchSetupError("the batch loop needs controller wait_for_setpoint (lockstep)")
    dt = round(1e9 / rate) / 1e9
    observer_config = None
    if observer is not None:
        observer_config = ObserverConfig(
            omega=float(observer["omega_o"]), dt=dt,
            fal_delta=(float(observer["fal_delta_pitch"]), float(observer["fal_delta_altitude"])),
            use_jacobians=bool(observer["use_jacobians"]),
            use_rate_state=bool(observer["use_rate_state"]),
            actuator_model=bool(observer["actuator_model"]))
    six_dof_controller = controller["model"] == "6dof"
    controller_config = controller_node.core_config(controller, dt, model_params)
    times, points, interpolation = (), (), "linear"
    if setpoint["kind"] == "waypoints":
        times, points, interpolation = load_waypoints(setpoint["waypoint_file"])
    target = Setpoint(
        kind=setpoint["kind"], position=tuple(setpoint["position"]),
        step_to=tuple(setpoint["step_to"]), step_time=setpoint["step_time_s"],
        sine_axis=setpoint["sine_axis"], sine_amplitude=setpoint["sine_amplitude_m"],
        sine_period=setpoint["sine_period_s"], waypoint_times=times,
        waypoint_positions=points, interpolation=interpolation)
    estimator_keys = {"expected_rate_hz", "position_noise_m", "attitude_noise_rad",
                      "acceleration_psd", "angular_acceleration_psd", "initial_velocity_std_mps",
                      "initial_angular_rate_std_radps", "max_speed_mps",
                      "max_angular_rate_radps", "jump_margin_m", "jump_margin_rad",
                      "quaternion_norm_tolerance", "reset_gap_s"}
    return LoopSetup(
        control_rate_hz=rate,
        duration_s=float(plant["duration_s"]),
        physics_substeps=round(ratio),
        plant_model=str(plant["model"]),
        plant_params=plant_params,
        model_params=model_params,
        limits=SafetyLimits(plant["ground_z_m"], math.radians(plant["max_tilt_deg"]),
                            plant["max_body_rate"], wall=_wind_wall(plant)),
        initial_position=tuple(float(x) for x in plant["initial_position"]),
        initial_attitude=str(plant["initial_attitude"]),
        imu=ImuNoise(plant["gyro_noise_std"], plant["gyro_bias_std"], plant["accel_noise_std"],
                     plant["accel_bias_std"]),
        max_wind_speed=float(plant["max_wind_speed"]),
        max_lumped_disturbance=float(plant["max_lumped_disturbance"]),
        winds=tuple(winds),
        emulator=EmulatorConfig(
            frame=emulator["mocap_frame"], rate_divisor=int(emulator["rate_divisor"]),
            latency_ticks=int(emulator["latency_ticks"]),
            position_noise_m=float(emulator["position_noise_m"]),
            attitude_noise_rad=float(emulator["attitude_noise_rad"]),
            dropout_probability=float(emulator["dropout_probability"]),
            dropout_windows_s=dropout_windows_from_flat(emulator["dropout_windows_s"]),
            outlier_probability=float(emulator["outlier_probability"]),
            outlier_times_s=tuple(t for t in emulator["outlier_times_s"] if t >= 0.0),
            outlier_magnitude_m=float(emulator["outlier_magnitude_m"])),
        estimator=EstimatorConfig(frame=bridge["mocap_frame"],
                                  **{k: bridge[k] for k in estimator_keys}),
        pose_output=str(bridge["pose_output"]),
        observer_kind=None if observer is None else str(observer["kind"]),
        observer=observer_config,
        observer_schedule=(_odom_schedule(observer) if observer is not None
                           else OdomSchedule(0, 0)),
        observer_odom_timeout_s=float(observer["odom_timeout_s"]) if observer else 0.1,
        controller=controller_config,
        lateral_inputs="six_dof" if six_dof_controller else "never",
        controller_schedule=_odom_schedule(controller),
        controller_odom_timeout_s=float(controller["odom_timeout_s"]),
        initial_setpoint=tuple(float(x) for x in controller["initial_setpoint"]),
        setpoint=target,
        seed_offsets=dict(seed_offsets),
    )


def _wind_wall(plant: dict[str, Any]) -> WindWall | None:
    """The plant node's wind wall from its parameter values (None when off)."""
    if not plant.get("wind_wall", False):
        return None
    return WindWall(float(plant["wind_wall_x_m"]), float(plant["wind_wall_azimuth_deg"]))


def fawg_parts(values: dict[str, Any]) -> tuple[FanArrayGeometry, FanArraySettings]:
    """The FAWG node's geometry and settings from its parameter values."""
    extra = {}
    if "wall_azimuth_deg" in values:  # nodes that can turn the wall (crosswind studies)
        extra["azimuth_deg"] = float(values["wall_azimuth_deg"])
    geometry = FanArrayGeometry(
        module_rows=values["module_rows"], module_cols=values["module_cols"],
        fans_per_module_rows=values["fans_per_module_rows"],
        fans_per_module_cols=values["fans_per_module_cols"], fan_pitch=values["fan_pitch"],
        wall_center_ned=tuple(float(x) for x in values["wall_center_ned"]), **extra)
    settings = FanArraySettings(
        max_outlet_speed=values["max_outlet_speed"],
        spin_up_time_constant=values["spin_up_time_constant"],
        spread_rate=values["spread_rate"], command_rate_hz=values["command_rate_hz"])
    return geometry, settings


def dryden_parameters(values: dict[str, Any]) -> DrydenWindParameters:
    """The dryden node's physical-wind parameters."""
    return DrydenWindParameters(**{k: values[k] for k in dryden_node.DRYDEN_KEYS})


def lumped_parameters(values: dict[str, Any]) -> LumpedDrydenParameters:
    """The dryden node's lumped-mode parameters."""
    return LumpedDrydenParameters(**{k: values[k] for k in dryden_node.LUMPED_KEYS})
