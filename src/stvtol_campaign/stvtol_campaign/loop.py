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
A row that diverges stops being recorded at that tick (the graph run ends there) and is
parked at its start state so the other rows carry on. Rows must stay in step on the timing
decisions (odometry present, stale, safe output): a row that would take a different branch
raises :class:`RowsOutOfStepError`, and the caller re-runs the rows one by one.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from stvtol_campaign.nodeconfig import (
    LoopSetup,
    dryden_parameters,
    fawg_parts,
    lumped_parameters,
)
from stvtol_common.frames import HOVER_PITCH, pitch_to_quaternion
from stvtol_control.allocation import longitudinal_of
from stvtol_control.controller import ControllerInputs, FlightController
from stvtol_control.model import ChannelModel
from stvtol_control.observers import make_observer
from stvtol_dynamics import layout as L
from stvtol_dynamics.imu import ImuModel
from stvtol_dynamics.simulator import Outcome, PlantSimulator
from stvtol_dynamics.trim import hover_trim
from stvtol_mocap_bridge.batch_estimator import BatchPoseEstimator
from stvtol_mocap_bridge.emulator_core import MocapEmulator
from stvtol_wind.dryden_wind import DrydenWind
from stvtol_wind.fawg_generator import FanArrayWindGenerator
from stvtol_wind.fawg_profile import load_profile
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


def rotate(matrix: Array, vectors: Array) -> Array:
    """R·v for stacks (B, 3, 3) and (B, 3), as an elementwise sum: unlike
    ``Rotation.apply`` its rows do not depend on the batch size (row i = run i alone)."""
    return np.sum(matrix * vectors[:, None, :], axis=-1)


def nose_pitch(matrix: Array) -> Array:
    """θ = atan2(−n_z, n_x) of the nose axis n = R e_x (``stvtol_common.frames``), per row."""
    return np.arctan2(-matrix[:, 2, 0], matrix[:, 0, 0])


def pitch_of(quaternion: Array) -> Array:
    """θ of quaternions (B, 4) (x, y, z, w), batch-size independent."""
    return nose_pitch(Rotation.from_quat(quaternion).as_matrix())


class _Odometry:
    """The newest odometry per row, as the observer and controller decode it."""

    def __init__(self, batch: int) -> None:
        self.have = np.zeros(batch, dtype=bool)
        self.stamp_ns = np.full(batch, -1, dtype=np.int64)
        self.position = np.zeros((batch, 3))
        self.quaternion = np.tile([0.0, 0.0, 0.0, 1.0], (batch, 1))
        self.pitch = np.zeros(batch)
        self.velocity_ned = np.zeros((batch, 3))
        self.body_rates = np.zeros((batch, 3))

    def receive(self, stamp_ns: int, rows: NDArray[np.bool_], position: Array,
                quaternion: Array, velocity_body: Array, rates: Array) -> None:
        rows = rows & (stamp_ns > self.stamp_ns)
        if not np.any(rows):
            return
        q = quaternion / np.linalg.norm(quaternion, axis=-1, keepdims=True)
        matrix = Rotation.from_quat(q).as_matrix()
        velocity_ned = rotate(matrix, velocity_body)
        pitch = nose_pitch(matrix)
        self.have |= rows
        self.stamp_ns = np.where(rows, stamp_ns, self.stamp_ns)
        self.position = np.where(rows[:, None], position, self.position)
        self.quaternion = np.where(rows[:, None], q, self.quaternion)
        self.pitch = np.where(rows, pitch, self.pitch)
        self.velocity_ned = np.where(rows[:, None], velocity_ned, self.velocity_ned)
        self.body_rates = np.where(rows[:, None], rates, self.body_rates)


def _same(mask: NDArray[np.bool_], what: str) -> bool:
    if np.all(mask):
        return True
    if not np.any(mask):
        return False
    raise RowsOutOfStepError(f"rows differ on {what}")


def run_batch(setup: LoopSetup, seeds: Sequence[int], n_ticks: int | None = None,
              progress: Callable[[int], None] | None = None,
              progress_every: int = 200) -> BatchTraces:
    """Fly ``len(seeds)`` runs of ``setup`` together; ``n_ticks`` defaults to the full run.

    ``progress(run_ticks)`` is called every ``progress_every`` ticks with the run-ticks done
    since the last call.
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
    parked_state = plant.state.copy()
    imu = ImuModel(setup.imu, [s + offsets.get("plant", 0) for s in seeds])
    applied = np.tile(plant_trim.command(), (batch, 1))  # the plant's last valid command

    # -- wind nodes -----------------------------------------------------------------------
    fawg = dryden = lumped = None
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
    held_wind = {kind: np.zeros((batch, 3)) for kind in ("fawg", "dryden", "lumped")}

    # -- mocap emulator + bridge ----------------------------------------------------------
    emulator = MocapEmulator(setup.emulator, [s + offsets.get("mocap_emulator", 0)
                                              for s in seeds])
    bridge = BatchPoseEstimator(setup.estimator, batch)
    observer_odom = _Odometry(batch)
    controller_odom = _Odometry(batch)

    # -- observer and controller (node constructors) --------------------------------------
    model = ChannelModel(model_params)
    trim = model.trim
    observer = None
    if setup.observer is not None:
        observer = make_observer(setup.observer_kind, model, setup.observer, (batch,))
    used_stamp = np.full(batch, -1, dtype=np.int64)
    core = FlightController(model, setup.controller, (batch,))
    core.reset(np.tile(np.asarray(setup.initial_setpoint)[[0, 2]], (batch, 1)), trim.pitch)
    published = np.tile(trim.command(), (batch, 1))  # the controller's last published command

    nan = np.nan
    traces = BatchTraces(
        time=np.arange(n) * dt,
        truth=np.full((n, batch, 6), nan), reference=np.full((n, batch, 6), nan),
        estimate=np.full((n, batch, 6), nan), true_disturbance=np.full((n, batch, 3), nan),
        estimated_disturbance=np.full((n, batch, 3), nan), position=np.full((n, batch, 3), nan),
        target=np.full((n, batch, 3), nan), command=np.full((n, batch, 4), nan),
        ticks=np.zeros(batch, dtype=np.int64), reason=[None] * batch, safe_ticks=0,
        outcome=[None] * batch)
    alive = np.ones(batch, dtype=bool)
    zeros3 = np.zeros((batch, 3))
    limit = plant_params.servo_max_deflection
    done_since_report = 0

    for k in range(n):
        t_ns = k * period_ns
        t_s = t_ns / 1e9
        truth = plant.ground_truth()
        gyro, _ = imu.measure(truth.body_rates, zeros3)
        target = setup.setpoint.at(t_s)
        # wind nodes answer the tick's ground truth
        wind = np.zeros((batch, 3))
        lumped_input = np.zeros((batch, 3))
        if fawg is not None:
            if k == 0 and fawg_autostart:
                fawg.start(t_ns)
            fawg.advance(t_ns)
            sample = fawg.wind_at(truth.position)
            wind = wind + _checked(sample, setup.max_wind_speed, held_wind, "fawg")
        if dryden is not None:
            velocity_ned = rotate(Rotation.from_quat(truth.quaternion).as_matrix(),
                                  truth.velocity_body)
            sample = dryden.step_at(0.0 if k == 0 else dt, truth.position, velocity_ned)
            wind = wind + _checked(sample, setup.max_wind_speed, held_wind, "dryden")
        if lumped is not None:
            value = lumped.value if k == 0 else lumped.step(dt)
            sample = np.stack([np.zeros(batch), value[..., 1], value[..., 0]], axis=-1)
            lumped_input = lumped_input + _checked(sample, setup.max_lumped_disturbance,
                                                   held_wind, "lumped")
        # mocap emulator → bridge → odometry
        quaternion = truth.quaternion / np.linalg.norm(truth.quaternion, axis=-1, keepdims=True)
        for capture in emulator.step(k, t_ns, truth.position, quaternion):
            update = bridge.update(capture.stamp_ns, capture.position, capture.quaternion_xyzw,
                                   capture.delivered)
            position = update.position_ned
            for odom in (observer_odom, controller_odom):
                odom.receive(capture.stamp_ns, update.accepted, position,
                             update.quaternion_frd_ned, update.velocity_body,
                             update.angular_rate_body)
        # observer
        previous = trim.command() if k == 0 else published
        estimate_msg = disturbance_msg = None
        if observer is not None:
            have = observer_odom.have
            fresh = have & (observer_odom.stamp_ns > used_stamp) & (observer_odom.stamp_ns <= t_ns)
            y = np.where(fresh[:, None], np.stack([observer_odom.pitch,
                                                   observer_odom.position[:, 2]], -1), nan)
            used_stamp = np.where(fresh, observer_odom.stamp_ns, used_stamp)
            horizontal = np.where(have[:, None], np.stack([observer_odom.position[:, 0],
                                                           observer_odom.velocity_ned[:, 0]], -1),
                                  observer.horizontal)
            rates = np.stack([observer_odom.body_rates[:, 1], observer_odom.velocity_ned[:, 2]],
                             -1)
            x_hat, d_hat = observer.update(y, longitudinal_of(previous), dt, horizontal, rates)
            h = observer.horizontal
            pitch_msg = pitch_of(pitch_to_quaternion(x_hat[:, 0]))
            estimate_msg = np.stack([pitch_msg, x_hat[:, 1], x_hat[:, 2], x_hat[:, 3]], -1)
            disturbance_msg = d_hat
            traces.estimate[k] = np.stack([h[:, 0], h[:, 1], pitch_msg, x_hat[:, 2],
                                           x_hat[:, 1], x_hat[:, 3]], -1)
            traces.estimated_disturbance[k] = np.stack([np.zeros(batch), d_hat[:, 0],
                                                        d_hat[:, 1]], -1)
        # controller
        odom = controller_odom
        fresh_enough = odom.have & ((t_ns - odom.stamp_ns) * 1e-9
                                    <= setup.controller_odom_timeout_s)
        if _same(fresh_enough[alive] if np.any(alive) else fresh_enough, "odometry freshness"):
            esmc = core.law == "esmc"
            if esmc and not (np.all(np.isfinite(estimate_msg[alive]))
                             and np.all(np.isfinite(disturbance_msg[alive]))):
                raise RowsOutOfStepError("observer estimate not finite in a live row")
            lateral: dict[str, Array] = {}
            if setup.lateral_inputs == "always":
                lateral = dict(quaternion=odom.quaternion, body_rates=odom.body_rates)
            elif setup.lateral_inputs == "six_dof":
                lateral = dict(quaternion=odom.quaternion, body_rates=gyro,
                               lateral_position=np.stack([odom.position[:, 1],
                                                          odom.velocity_ned[:, 1]], -1),
                               lateral_setpoint=np.full(batch, target[1]))
            inputs = ControllerInputs(
                setpoint=np.tile(target[[0, 2]], (batch, 1)), position=odom.position[:, [0, 2]],
                velocity=odom.velocity_ned[:, [0, 2]], pitch=odom.pitch,
                pitch_rate=odom.body_rates[:, 1] if esmc else gyro[:, 1],
                estimate=estimate_msg if esmc else None,
                disturbance=disturbance_msg if esmc else None, **lateral)
            output = core.step(inputs)
            if not np.all(np.isfinite(output.command[alive])):
                raise RowsOutOfStepError("non-finite command in a live row")
            published = output.command
            ref = output.reference
            traces.reference[k] = np.stack([ref[:, 0], ref[:, 2],
                                            pitch_of(pitch_to_quaternion(ref[:, 4])),
                                            ref[:, 5], ref[:, 1], ref[:, 3]], -1)
        else:
            published = core.last_command.copy()
            traces.safe_ticks += 1
        # plant: sanitise, record, integrate, check
        finite = np.all(np.isfinite(published), axis=-1)
        clipped = published.copy()
        clipped[:, :2] = np.clip(clipped[:, :2], -limit, limit)
        clipped[:, 2:] = np.clip(clipped[:, 2:], 0.0, 1.0)
        applied = np.where(finite[:, None], clipped, applied)
        d = plant.true_disturbance(applied, wind, lumped_input)
        live = alive[:, None]
        traces.truth[k] = np.where(live, np.stack(
            [truth.position[:, 0], truth.velocity_ned[:, 0], pitch_of(quaternion),
             truth.body_rates[:, 1], truth.position[:, 2], truth.velocity_ned[:, 2]], -1), nan)
        traces.true_disturbance[k] = np.where(live, d[:, [L.D_U, L.D_Q, L.D_W]], nan)
        traces.position[k] = np.where(live, truth.position, nan)
        traces.target[k] = np.where(live, np.tile(target, (batch, 1)), nan)
        traces.command[k] = np.where(live, published, nan)
        for array in (traces.reference, traces.estimate, traces.estimated_disturbance):
            array[k] = np.where(live, array[k], nan)
        traces.ticks[alive] = k + 1
        plant.step(applied, wind, lumped_input)
        for b, stop in enumerate(plant.row_stops()):
            if stop is not None and alive[b]:  # diverged or hit the wind wall
                alive[b] = False
                traces.reason[b] = f"plant: run stopped, {stop.reason}"
                traces.outcome[b] = stop.outcome
        if not np.all(alive):
            state = plant.state.copy()
            state[~alive] = parked_state[~alive]
            plant.state = state
        done_since_report += int(np.sum(alive))
        if progress is not None and (k + 1) % progress_every == 0:
            progress(done_since_report)
            done_since_report = 0
        if not np.any(alive):
            break
    if progress is not None and done_since_report:
        progress(done_since_report)
    return traces


def _checked(sample: Array, limit: float, held: dict[str, Array], kind: str) -> Array:
    """The plant's input check: non-finite or beyond ``limit`` → hold the last valid sample."""
    ok = np.all(np.isfinite(sample), axis=-1) & (np.max(np.abs(
        np.nan_to_num(sample, nan=np.inf)), axis=-1) <= limit)
    held[kind] = np.where(ok[:, None], sample, held[kind])
    return held[kind]
