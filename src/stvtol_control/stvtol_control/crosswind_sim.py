"""ROS-free 6-DOF closed loop with the lateral loops on (tests, crosswind sweeps).

A deliberately small sibling of :mod:`stvtol_control.simulation` for the lateral path
(docs/design.md §5 6-DOF plant, §8 lateral hold and allocation): one 6-DOF
:class:`~stvtol_dynamics.simulator.PlantSimulator` (a batch of rows), flown by the
:class:`~stvtol_control.controller.FlightController` with the measured attitude, body rates
and lateral position (y, v_y) — what the ``controller`` node feeds it with ``model: 6dof``.
Per tick k: measure (truth + optional white noise, one generator per row), update the observer
(ESMC only) with the previous command, compute command k, add the optional actuator bias (a
servo/motor trim error: a constant roll/yaw disturbance moment), integrate to t_{k+1}.

Wind: a constant NED vector, optionally ramped from 0 over ``wind_ramp_s``, or any
``wind_field(t, positions) -> NED wind`` (e.g. a :class:`stvtol_wind.fawg_generator.
FanArrayWindGenerator` evaluated at the true position, as the ``fawg`` node does). The vehicle
starts at the still-air trim at ``start_position`` and holds it. Deterministic for a seed.
With ``wall`` (:func:`wall_of` a FAWG geometry, straight or turned) crossing the fan wall's
plane ends the run as "hit the wind wall" (``CrosswindResult.outcome``), checked every tick;
divergence every 10 ticks.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from stvtol_control.allocation import longitudinal_of
from stvtol_control.controller import ControllerConfig, ControllerInputs, FlightController
from stvtol_control.lateral import roll_yaw_errors
from stvtol_control.model import ChannelModel
from stvtol_control.observers import ObserverConfig, make_observer
from stvtol_dynamics import layout as L
from stvtol_dynamics.parameters import VehicleParameters
from stvtol_dynamics.simulator import Outcome, PlantSimulator, SafetyLimits, WindWall
from stvtol_wind.fawg_geometry import FanArrayGeometry

Array = NDArray[np.float64]


def wind_from(speed: float, from_direction_deg: float) -> tuple[float, float, float]:
    """NED wind vector [m/s] of ``speed`` blowing FROM azimuth ``from_direction_deg``
    (clockwise from north, 0 = head-on to the hovering vehicle's belly)."""
    angle = np.radians(from_direction_deg)
    return (-speed * float(np.cos(angle)), -speed * float(np.sin(angle)), 0.0)


def wall_of(geometry: FanArrayGeometry) -> WindWall:
    """The wind wall of a :class:`stvtol_wind.fawg_geometry.FanArrayGeometry` (its plane x_w =
    ``wall_x`` turned by ``azimuth_deg``), as the graph runner gives it to the plant."""
    return WindWall(geometry.wall_x, float(geometry.azimuth_deg))


@dataclass(frozen=True)
class CrosswindRun:
    """One closed-loop 6-DOF run (see the module docstring); angles in rad, SI units."""

    seeds: tuple[int, ...] = (0,)
    duration: float = 3.0
    dt: float = 0.005
    substeps: int = 5
    controller: ControllerConfig = field(default_factory=lambda: ControllerConfig(law="pid"))
    observer: ObserverConfig = field(default_factory=lambda: ObserverConfig(actuator_model=True))
    wind: tuple[float, float, float] = (0.0, 0.0, 0.0)
    wind_ramp_s: float = 0.0
    initial_roll_yaw: tuple[float, float] = (0.0, 0.0)
    #: Added to every command [δ_L, δ_R, σ_L, σ_R] before the plant (a trim error).
    command_bias: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    #: White-noise stds: position [m], velocity [m/s], attitude [rad], rates [rad/s].
    noise: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    lateral_position: bool = True
    #: NED start = hover target [m].
    start_position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    #: (t [s], true positions (batch, 3)) → NED wind (batch, 3); overrides ``wind``.
    wind_field: Callable[[float, Array], Array] | None = None
    #: The fan wall (crossing its plane ends the run), e.g. ``wall_of(generator.geometry)``.
    wall: WindWall | None = None


@dataclass
class CrosswindResult:
    """Time series (ticks, batch, …): position NED, roll/yaw (φ, ψ), pitch θ, commands, the
    lateral reference (y_d, φ_r, ψ_r); ``diverged`` the plant's reason or None."""

    time: Array
    position: Array
    roll_yaw: Array
    pitch: Array
    command: Array
    longitudinal: Array
    lateral_reference: Array
    diverged: str | None  # why the run stopped early (divergence or the wind wall), or None
    outcome: Outcome = Outcome.COMPLETED


def fly(run: CrosswindRun, params: VehicleParameters) -> CrosswindResult:
    """Fly ``run`` on the 6-DOF plant from the still-air hover trim at the origin."""
    seeds = np.asarray(run.seeds, dtype=np.int64)
    batch = seeds.shape
    model = ChannelModel(params)
    trim = model.trim
    plant = PlantSimulator(params, "6dof", run.dt, run.substeps, SafetyLimits(wall=run.wall))
    start = trim.longitudinal_state()
    x0, y0, z0 = (float(v) for v in run.start_position)
    start[L.LON_X], start[L.LON_Z] = x0, z0
    plant.reset(np.broadcast_to(start, batch + (6,)),
                np.broadcast_to(trim.actuator_state(params), batch + (4,)))
    if any(run.initial_roll_yaw):
        state = plant.state.copy()
        roll, yaw = run.initial_roll_yaw
        rotated = (Rotation.from_quat(state[..., 6:10].reshape(-1, 4))
                   * Rotation.from_rotvec([roll, 0.0, yaw])).as_quat()
        state[..., 6:10] = rotated.reshape(state[..., 6:10].shape)
        plant.set_state(state)
    esmc = run.controller.law == "esmc"
    # The observer starts itself from the first measurement and the trim command
    # (stvtol_control.observers), as in the nodes.
    observer = make_observer("scfo", model, run.observer, batch) if esmc else None
    if y0 != 0.0:
        state = plant.state.copy()
        state[..., 1] = y0
        plant.set_state(state)
    controller = FlightController(model, run.controller, batch)
    controller.reset(np.broadcast_to([start[L.LON_X], start[L.LON_Z]], batch + (2,)),
                     start[L.LON_PITCH], command=trim.command())
    generators = [np.random.default_rng([int(s), 8]) for s in seeds.ravel()]
    stds = np.repeat(np.asarray(run.noise, float), 3)  # p(3) v(3) att(3) rates(3)
    full_wind = np.broadcast_to(np.asarray(run.wind, float), batch + (3,))
    bias = np.asarray(run.command_bias, float)
    previous = np.broadcast_to(trim.command(), batch + (4,)).copy()
    n_ticks = int(round(run.duration / run.dt))
    out: dict[str, list[Array]] = {k: [] for k in ("position", "roll_yaw", "pitch", "command",
                                                   "longitudinal", "lateral_reference")}
    diverged = None
    outcome = Outcome.COMPLETED
    for k in range(n_ticks):
        t = k * run.dt
        ramp = 1.0 if run.wind_ramp_s <= 0.0 else min(1.0, t / run.wind_ramp_s)
        truth = plant.ground_truth()
        if run.wall is not None and np.any(run.wall.past(truth.position) >= 0.0):
            stop = plant.check(truth)
            if stop is not None:
                diverged, outcome = stop.reason, stop.outcome
                break
        draws = np.stack([g.standard_normal(12) for g in generators]).reshape(batch + (12,))
        noise = draws * stds
        position = truth.position + noise[..., 0:3]
        velocity = truth.velocity_ned + noise[..., 3:6]
        attitude = (Rotation.from_quat(truth.quaternion.reshape(-1, 4))
                    * Rotation.from_rotvec(noise[..., 6:9].reshape(-1, 3))).as_quat()
        attitude = attitude.reshape(batch + (4,))
        rates = truth.body_rates + noise[..., 9:12]
        pitch = truth.longitudinal[..., L.LON_PITCH] + noise[..., 7]
        estimate = disturbance = None
        if observer is not None:
            y = np.stack([pitch, position[..., 2]], axis=-1)
            horizontal = np.stack([position[..., 0], velocity[..., 0]], axis=-1)
            observer.update(y, longitudinal_of(previous), run.dt, horizontal,
                            rates=np.stack([rates[..., 1], velocity[..., 2]], axis=-1))
            estimate, disturbance = observer.estimate, observer.disturbance
        inputs = ControllerInputs(
            setpoint=np.broadcast_to([x0, z0], batch + (2,)), position=position[..., [0, 2]],
            velocity=velocity[..., [0, 2]], pitch=pitch, pitch_rate=rates[..., 1],
            estimate=estimate, disturbance=disturbance, quaternion=attitude, body_rates=rates,
            lateral_position=(np.stack([position[..., 1], velocity[..., 1]], axis=-1)
                              if run.lateral_position else None),
            lateral_setpoint=y0)
        output = controller.step(inputs)
        out["position"].append(truth.position)
        out["roll_yaw"].append(roll_yaw_errors(truth.quaternion))
        out["pitch"].append(truth.longitudinal[..., L.LON_PITCH])
        out["command"].append(output.command)
        out["longitudinal"].append(output.longitudinal_unsaturated)
        out["lateral_reference"].append(output.lateral_reference)
        applied = np.clip(output.command + bias, [-params.servo_max_deflection] * 2 + [0.0] * 2,
                          [params.servo_max_deflection] * 2 + [1.0] * 2)
        wind = (ramp * full_wind if run.wind_field is None
                else np.asarray(run.wind_field(t, truth.position), float))
        plant.step(applied, wind, np.zeros(batch + (3,)))
        previous = output.command
        if k % 10 == 0 or k == n_ticks - 1:
            stop = plant.check()
            if stop is not None:
                diverged, outcome = stop.reason, stop.outcome
                break
    return CrosswindResult(time=np.arange(len(out["position"])) * run.dt,
                           **{k: np.asarray(v) for k, v in out.items()}, diverged=diverged,
                           outcome=outcome)
