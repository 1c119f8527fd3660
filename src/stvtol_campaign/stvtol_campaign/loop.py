"""The lockstep graph as one vectorised loop over B runs (docs/design.md §2, §4).

Each tick k reproduces, for every batch row, what the ROS graph does in lockstep at 200 Hz:

1. plant publishes the ground truth and the IMU of the state at t_k (gyro: bias + noise from
   the plant's seeded generator);
2. setpoint evaluates the target at t_k; the wind nodes answer the tick's truth (FAWG: advance
   the fan model to t_k, wind at the true position; Dryden: step by the stamp difference,
   Δt = 0 at tick 0; lumped: the stationary start at tick 0, then a step per tick);
3. mocap emulator captures at t_k and releases the capture of tick k − ℓ; the bridge estimator
   turns it into odometry (measured pose, filtered velocity and body rates);
4. observer: previous command (tick 0: the still-air trim), newest odometry not yet used as y
   (else predict), horizontal (x, u) from the newest odometry;
5. controller: safe output (last command held, core not stepped) without odometry or when it
   is older than ``odom_timeout_s``; otherwise the core steps on the observer's published
   estimate (pitch through the quaternion of the state message, as the controller decodes it)
   or, for the PID, on the measurement and the gyro;
6. plant: sanitises the command (clamp; a non-finite command holds the last valid one), records
   the true disturbance, integrates to t_{k+1}, checks divergence and, with a fan-array wind
   generator, the wind wall (a row that crossed its plane ends as "hit the wind wall").

Every core is the class the node uses, batched over rows with one seeded generator per row per
random source (seeds offset per source as the run planner does), so row i equals the same
seed run alone (batch size 1), and both equal the graph run up to floating-point round-off.
The ticks run compiled (:func:`stvtol_campaign.engine.run_ticks`, one call per chunk of
``progress_every`` ticks) on the cores' own state arrays; what does not depend on the
vehicle's state (setpoints, fan speeds, the lumped disturbance, every random draw) is prepared
per chunk by the cores themselves. A row that diverges stops being recorded at that tick (the
graph run ends there) and is parked at its start state so the other rows carry on. Rows must
stay in step on the timing decisions (odometry present, stale, safe output): a row that would
take a different branch raises :class:`RowsOutOfStepError`, and the caller re-runs the rows
one by one.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import get_type_hints

import numpy as np
from numpy.typing import NDArray

from stvtol_campaign.engine import (
    COMMAND_NOT_FINITE,
    ESTIMATE_NOT_FINITE,
    LATERAL_NONE,
    LATERAL_SIX_DOF,
    OUT_OF_STEP,
    SINGULAR_INPUT_MATRIX,
    ZERO_QUATERNION,
    TickSettings,
    run_ticks,
)
from stvtol_campaign.nodeconfig import (
    LoopSetup,
    dryden_parameters,
    fawg_parts,
    lumped_parameters,
)
from stvtol_common.frames import HOVER_PITCH
from stvtol_control.controller import FlightController
from stvtol_control.model import ChannelModel
from stvtol_control.observers import ObserverConfig, make_observer
from stvtol_dynamics.imu import ImuModel
from stvtol_dynamics.simulator import Outcome, PlantSimulator
from stvtol_dynamics.trim import hover_trim
from stvtol_mocap_bridge.batch_estimator import BatchPoseEstimator
from stvtol_mocap_bridge.emulator_core import MocapEmulator
from stvtol_wind.dryden_wind import DrydenWind
from stvtol_wind.fawg_generator import FanArrayWindGenerator
from stvtol_wind.fawg_profile import load_profile
from stvtol_wind.kernels.dryden import DrydenConstants
from stvtol_wind.kernels.fawg import JetConstants
from stvtol_wind.lumped import LumpedDryden

Array = NDArray[np.float64]

#: Recorded channels, in the order of the analysis (``stvtol_analysis.signals.STATES``).
STATES = ("X", "u", "theta", "q", "Z", "w")
#: Disturbance channels (``stvtol_analysis.signals.DISTURBANCES``).
DISTURBANCES = ("d_u", "d_q", "d_w")


class RowsOutOfStepError(RuntimeError):
    """Batch rows need different timing branches this tick (e.g. one row's odometry is
    stale); the batch cannot advance them together."""


@dataclass
class BatchTraces:
    """What the graph's bag would hold, per tick and row: arrays (ticks, B, …).

    ``ticks[b]`` is how many ticks row b recorded (fewer when it diverged); samples past it
    are NaN. ``reason[b]`` is why row b stopped early, or None; ``outcome[b]`` the
    :class:`~stvtol_dynamics.simulator.Outcome` (diverged or hit the wind wall), or None.
    """

    time: Array  # (N,) [s]
    truth: Array  # (N, B, 6) X, u, θ, q, Z, w
    reference: Array  # (N, B, 6), NaN where the controller held its command
    estimate: Array  # (N, B, 6)
    true_disturbance: Array  # (N, B, 3) d_u, d_q, d_w
    estimated_disturbance: Array  # (N, B, 3)
    position: Array  # (N, B, 3) NED [m]
    target: Array  # (N, B, 3) NED [m]
    command: Array  # (N, B, 4) published command
    ticks: NDArray[np.int64]
    reason: list[str | None]
    safe_ticks: int  # ticks whose command was the held one (all rows alike)
    outcome: list[Outcome | None] = field(default_factory=list)
    #: (N, B, 4) the true attitude quaternion, body FRD → NED (x, y, z, w), normalised.
    attitude: Array | None = None
    #: (N, B, 2) the sliding variable s = λ∘e₁ + e₂ (θ, z) the controller's law computed
    #: [rad/s, m/s], NaN where it held its command.
    sliding: Array | None = None


def _dummy(constants_type: type) -> tuple:
    """A named tuple of ``constants_type`` with zero fields: the kernel argument of a part the
    run does not have (the compiled tick then has one type signature for every setup)."""
    return constants_type(*(0 if kind is int else 0.0
                            for kind in get_type_hints(constants_type).values()))


def run_batch(setup: LoopSetup, seeds: Sequence[int], n_ticks: int | None = None,
              progress: Callable[[int], None] | None = None,
              progress_every: int = 200,
              disturbance: Callable[[Array], Array] | None = None) -> BatchTraces:
    """Fly ``len(seeds)`` runs of ``setup`` together; ``n_ticks`` defaults to the full run.

    ``progress(run_ticks)`` is called every ``progress_every`` ticks with the run-ticks done
    since the last call. ``disturbance(t)`` maps the tick times t [s] of a chunk, shape (n,),
    to a deterministic lumped disturbance (d_q [rad/s²], d_w [m/s²]) per tick and row, shape
    (n, B, 2), that the plant takes as a lumped input — added to the scenario's lumped Dryden
    if it has one, through the same input check (e.g. known step, ramp or sine disturbances
    for the observers' convergence).
    """
    seeds = [int(s) for s in seeds]
    batch = len(seeds)
    if batch < 1:
        raise ValueError("run_batch needs at least one seed")
    offsets = setup.seed_offsets
    n = setup.n_ticks if n_ticks is None else int(n_ticks)
    period_ns = round(1e9 / setup.control_rate_hz)
    dt = period_ns / 1e9
    plant_params, model_params = setup.plant_params, setup.model_params

    # -- plant (plant node constructor) ---------------------------------------------------
    plant = PlantSimulator(plant_params, setup.plant_model, dt, setup.physics_substeps,
                           setup.limits)
    plant_trim = hover_trim(plant_params)
    x0, _, z0 = setup.initial_position
    pitch0 = plant_trim.pitch if setup.initial_attitude == "trim" else HOVER_PITCH
    start_state = np.array([x0, z0, 0.0, 0.0, pitch0, 0.0])
    plant.reset(np.tile(start_state, (batch, 1)),
                np.tile(plant_trim.actuator_state(plant_params), (batch, 1)))
    plant.state = np.ascontiguousarray(plant.state)
    parked_state = plant.state.copy()
    imu = ImuModel(setup.imu, [s + offsets.get("plant", 0) for s in seeds])
    applied = np.tile(plant_trim.command(), (batch, 1))  # the plant's last valid command

    # -- wind nodes -----------------------------------------------------------------------
    fawg = dryden = lumped = None
    fawg_autostart = False
    for source in setup.winds:
        row_seeds = np.array([s + source.seed_offset for s in seeds])
        if source.kind == "fawg":
            geometry, settings = fawg_parts(source.values)
            fawg = FanArrayWindGenerator(geometry, load_profile(str(source.values["profile"])),
                                         settings, seeds=row_seeds, start_ns=None)
            fawg_autostart = bool(source.values["autostart"])
        elif source.kind == "dryden":
            dryden = DrydenWind(dryden_parameters(source.values), row_seeds,
                                altitude_m=source.values["altitude_offset"])
        else:
            lumped = LumpedDryden(lumped_parameters(source.values), row_seeds)
    held_wind = np.zeros((3, batch, 3))  # fawg, dryden, lumped: the last valid sample

    # -- mocap emulator + bridge ----------------------------------------------------------
    emulator = MocapEmulator(setup.emulator, [s + offsets.get("mocap_emulator", 0)
                                              for s in seeds])
    bridge = BatchPoseEstimator(setup.estimator, batch)
    divisor, latency = int(setup.emulator.rate_divisor), int(setup.emulator.latency_ticks)
    slots = latency // divisor + 1
    pending = (np.zeros((slots, batch, 3)), np.tile([0.0, 0.0, 0.0, 1.0], (slots, batch, 1)),
               np.zeros((slots, batch), dtype=np.bool_))
    odometry = (np.zeros(batch, dtype=np.bool_), np.full(batch, -1, dtype=np.int64),
                np.zeros((batch, 3)), np.tile([0.0, 0.0, 0.0, 1.0], (batch, 1)),
                np.zeros(batch), np.zeros((batch, 3)), np.zeros((batch, 3)))

    # -- observer and controller (node constructors) --------------------------------------
    model = ChannelModel(model_params)
    trim = model.trim
    observer = (make_observer(setup.observer_kind, model, setup.observer, (batch,))
                if setup.observer is not None
                else make_observer("leso", model, ObserverConfig(), (batch,)))
    observer.check(dt)  # raises for an unstable discretisation, as the node does
    observer_prefix, observer_states = observer.kernel_arguments()
    # what the engine reads back for the messages: x̂ rows, horizontal, f(x̂), the lag term
    z_rows, horizontal_rows, f_rows, _, _, _, _, lag_rows, _ = observer_states
    used_stamp = np.full(batch, -1, dtype=np.int64)
    core = FlightController(model, setup.controller, (batch,))
    core.reset(np.tile(np.asarray(setup.initial_setpoint)[[0, 2]], (batch, 1)), trim.pitch)
    law_prefix, law_states, finish_prefix, finish_states = core.kernel_arguments()
    core.last_command = np.array(core.last_command, dtype=float, order="C")
    published = np.tile(trim.command(), (batch, 1))  # the controller's last published command

    nan = np.nan
    traces = BatchTraces(
        time=np.arange(n) * dt,
        truth=np.full((n, batch, 6), nan), reference=np.full((n, batch, 6), nan),
        estimate=np.full((n, batch, 6), nan), true_disturbance=np.full((n, batch, 3), nan),
        estimated_disturbance=np.full((n, batch, 3), nan), position=np.full((n, batch, 3), nan),
        target=np.full((n, batch, 3), nan), command=np.full((n, batch, 4), nan),
        ticks=np.zeros(batch, dtype=np.int64), reason=[None] * batch, safe_ticks=0,
        outcome=[None] * batch, attitude=np.full((n, batch, 4), nan),
        sliding=np.full((n, batch, 2), nan))
    alive = np.ones(batch, dtype=np.bool_)
    stops = (np.zeros(batch, dtype=np.int64), np.zeros(batch), np.zeros(batch, dtype=np.int64),
             np.zeros((batch, 3)))
    safe_ticks = np.zeros(1, dtype=np.int64)
    live_ticks = np.zeros(1, dtype=np.int64)
    check = np.zeros((batch, 2))

    limits = plant.limits
    wall = limits.wall
    north, east, _ = wall.normal if wall is not None else (0.0, 0.0, 0.0)
    gains = core.esmc.gains
    settings = TickSettings(
        period_ns=int(period_ns), dt=float(dt), substeps=int(setup.physics_substeps),
        model=int(plant.model.kind), servo_limit=float(plant_params.servo_max_deflection),
        max_wind_speed=float(setup.max_wind_speed),
        max_lumped=float(setup.max_lumped_disturbance),
        odom_timeout_s=float(setup.controller_odom_timeout_s),
        lateral=LATERAL_SIX_DOF if setup.lateral_inputs == "six_dof" else LATERAL_NONE,
        esmc=core.law == "esmc", min_det=float(gains.min_det),
        max_condition=float(gains.max_condition), ground_z=float(limits.ground_z),
        has_wall=wall is not None, wall_north=float(north), wall_east=float(east),
        wall_x=float(wall.x) if wall is not None else 0.0,
        max_distance=float(limits.max_distance), max_tilt=float(limits.max_tilt_from_vertical),
        max_rate=float(limits.max_body_rate), has_fawg=fawg is not None,
        has_dryden=dryden is not None,
        has_lumped=lumped is not None or disturbance is not None,
        has_observer=setup.observer is not None, rate_divisor=divisor, latency_ticks=latency)
    if fawg is not None:
        jets = fawg.flow.constants
        center_y, center_z = fawg.flow.fan_centers
        fans = int(np.prod(fawg.fans.speeds.shape[1:]))
    else:
        jets, center_y, center_z, fans = _dummy(JetConstants), np.zeros(1), np.zeros(1), 1
    if dryden is not None:
        dryden_constants, dryden_state = dryden._constants, dryden._state
        dryden_sigmas, draws = dryden._sigmas, (dryden._draws,)
    else:
        dryden_constants, dryden_state = _dummy(DrydenConstants), np.zeros((batch, 5))
        dryden_sigmas, draws = np.zeros((batch, 3)), (1,)

    done_since_report = 0
    k = 0
    while k < n:
        count = min(int(progress_every), n - k)
        ticks_ns = (k + np.arange(count)) * period_ns
        targets = np.ascontiguousarray(setup.setpoint.at(ticks_ns / 1e9), dtype=float)
        gyro_noise = np.ascontiguousarray(imu.draw_noise(count)[0])
        fan_speeds = np.zeros((count, batch, fans))
        lumped_values = np.zeros((count, batch, 2))
        dryden_normals = np.zeros((count, batch) + tuple(draws))
        for i, t_ns in enumerate(ticks_ns.tolist()):
            if fawg is not None:
                if k + i == 0 and fawg_autostart:
                    fawg.start(t_ns)
                fawg.advance(t_ns)
                fan_speeds[i] = fawg.fans.speeds.reshape(batch, -1)
            if lumped is not None:
                lumped_values[i] = lumped.value if k + i == 0 else lumped.step(dt)
            if dryden is not None:
                dryden_normals[i] = dryden._draw()
        if disturbance is not None:
            lumped_values += np.broadcast_to(disturbance(ticks_ns / 1e9), lumped_values.shape)
        capture_normals = np.zeros((count, batch, 9))
        capture_uniforms = np.zeros((count, batch, 2))
        capture_drop = np.zeros(count, dtype=np.bool_)
        capture_outlier = np.zeros(count, dtype=np.bool_)
        captured = np.flatnonzero((k + np.arange(count)) % divisor == 0)
        (capture_normals[captured], capture_uniforms[captured], capture_drop[captured],
         capture_outlier[captured]) = emulator.plan_captures(ticks_ns[captured].tolist())
        live_ticks[0] = 0
        status, reached = run_ticks(
            settings, k, count, plant.model.constants, plant.nominal.constants, plant.state,
            parked_state, applied, alive, *stops, imu.gyro_bias, gyro_noise, targets, jets,
            center_y, center_z, fan_speeds, dryden_constants, dryden_state, dryden_sigmas,
            dryden_normals, lumped_values, held_wind, emulator._constants,
            emulator._world_inverse, emulator._backward, capture_normals, capture_uniforms,
            capture_drop, capture_outlier, *pending, bridge._constants, bridge._world,
            bridge._forward, bridge.flags, bridge.state, bridge.counters, *odometry,
            observer_prefix, observer_states, z_rows, horizontal_rows, f_rows, lag_rows,
            used_stamp, law_prefix, law_states,
            finish_prefix, finish_states, core.previous_input.reshape(-1, 2),
            core.actuators.state.reshape(-1, 2), core.last_command, published, traces.truth,
            traces.reference, traces.estimate, traces.true_disturbance,
            traces.estimated_disturbance, traces.position, traces.target, traces.command,
            traces.attitude, traces.sliding, traces.ticks, safe_ticks, live_ticks, check)
        if status == OUT_OF_STEP:
            raise RowsOutOfStepError("rows differ on odometry freshness")
        if status == ESTIMATE_NOT_FINITE:
            raise RowsOutOfStepError("observer estimate not finite in a live row")
        if status == COMMAND_NOT_FINITE:
            raise RowsOutOfStepError("non-finite command in a live row")
        if status == SINGULAR_INPUT_MATRIX:
            core.esmc.check(check)
        if status == ZERO_QUATERNION:
            raise ValueError("quaternion has zero or NaN norm")
        done_since_report += int(live_ticks[0])
        if progress is not None:
            progress(done_since_report)
            done_since_report = 0
        k = reached
        if not np.any(alive):
            break
    traces.safe_ticks = int(safe_ticks[0])
    code, value, tick, position = stops
    for b in np.flatnonzero(code):
        time = 0.0
        for _ in range(int(tick[b]) + 1):
            time += dt
        stop = plant.stop_of(int(code[b]), float(value[b]), position[b], time)
        traces.reason[b] = f"plant: run stopped, {stop.reason}"
        traces.outcome[b] = stop.outcome
    return traces
