"""ROS-free closed-loop runs on the plant core (tests, benchmarks, Monte Carlo).

A batch of plants (:class:`stvtol_dynamics.simulator.PlantSimulator`, one row per seed) under
the lumped Dryden disturbance (:mod:`stvtol_wind.lumped`, seeded per row) is flown by the
:class:`FlightController`. Per tick k, in the lockstep order of docs/design.md §4:

1. measure: y = (θ, z) + mocap noise, (x, u) + noise, gyro q + noise (one Generator per row);
2. every observer updates with y_k and the previous command u_{k−1};
3. the controller computes command k (ESMC on the ``driver`` observer, or PID on y);
4. the true disturbance d_k = actual − nominal acceleration with command k is recorded;
5. the plant integrates to t_{k+1} with command k held.

The run stops when the plant's check (:meth:`~stvtol_dynamics.simulator.PlantSimulator.check`)
ends it — divergence (every ``DIVERGENCE_CHECK_EVERY`` ticks) or, with ``Scenario.wall``, the
vehicle crossing the wind wall's plane (every tick) — with ``RunResult.outcome`` "diverged" or
"hit the wind wall" and the reason in ``RunResult.diverged``.

Extra observers can run "passively" on the same measurements (same noise draw), which is how the
observer comparison is made on identical data.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from stvtol_control.allocation import longitudinal_of
from stvtol_control.controller import ControllerConfig, ControllerInputs, FlightController
from stvtol_control.model import ChannelModel
from stvtol_control.observers import Observer, ObserverConfig, make_observer
from stvtol_control.setpoints import Setpoint
from stvtol_dynamics import layout as L
from stvtol_dynamics.parameters import VehicleParameters
from stvtol_dynamics.simulator import Outcome, PlantSimulator, SafetyLimits, WindWall
from stvtol_dynamics.trim import hover_trim
from stvtol_wind.lumped import LumpedDryden, LumpedDrydenParameters

Array = NDArray[np.float64]

#: Ticks between two divergence checks of the plant (the check costs ~0.5 ms).
DIVERGENCE_CHECK_EVERY = 10


@dataclass(frozen=True)
class MeasurementNoise:
    """Mocap pitch [rad], position [m], velocity [m/s]; gyro [rad/s] white-noise stds."""

    pitch: float = 0.002
    position: float = 0.001
    velocity: float = 0.03
    gyro: float = 0.002


@dataclass(frozen=True)
class Scenario:
    """A closed-loop run. ``observers`` maps names to (kind, ObserverConfig); ``driver`` names
    the one feeding the ESMC (ignored by the PID)."""

    seeds: tuple[int, ...] = (0,)
    duration: float = 5.0
    dt: float = 0.005
    substeps: int = 5
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    observers: dict[str, tuple[str, ObserverConfig]] = field(
        default_factory=lambda: {"scfo": ("scfo", ObserverConfig())})
    driver: str = "scfo"
    setpoint: Setpoint = field(default_factory=Setpoint)
    lumped: LumpedDrydenParameters | None = field(default_factory=LumpedDrydenParameters)
    wind: tuple[float, float, float] = (0.0, 0.0, 0.0)
    noise: MeasurementNoise = field(default_factory=MeasurementNoise)
    start_upright: bool = False
    #: The wind grows linearly from 0 to ``wind`` over this time [s] (0 = constant).
    wind_ramp_time: float = 0.0
    #: Deterministic injected (d_u, d_w, d_q)(t) added to the lumped disturbance, or None.
    injected: Callable[[float], Array] | None = None
    model: str = "3dof"
    #: Start trimmed for ``wind`` (pitch, actuators, outer-loop integrator; the observers
    #: start converged on it: x̂₃ holds that trim, actuator model at the trim), wind on
    #: from t = 0.
    start_at_wind_trim: bool = False
    #: Initial (roll, yaw) perturbation [rad] for 6-DOF runs.
    initial_roll_yaw: tuple[float, float] = (0.0, 0.0)
    #: The fan-array wind generator's wall (crossing its plane ends the run), or None.
    wall: WindWall | None = None


@dataclass
class RunResult:
    """Time series, shape (ticks, batch, …)."""

    time: Array
    truth: Array  # (x, z, u, w, θ, q)
    disturbance: Array  # true (d_q, d_w)
    estimates: dict[str, Array]  # (θ̂, ẑ, q̂, ŵ)
    disturbance_estimates: dict[str, Array]  # (d̂_q, d̂_w)
    command: Array
    unsaturated: Array
    reference: Array  # (x_r, z_r, u_r, w_r, θ_r, q_r)
    sliding: Array
    setpoint: Array
    quaternion: Array  # body FRD → NED (x, y, z, w)
    diverged: str | None  # why the run stopped early (divergence or the wind wall), or None
    outcome: Outcome = Outcome.COMPLETED


def run(scenario: Scenario, params: VehicleParameters,
        plant_params: VehicleParameters | None = None) -> RunResult:
    """Fly ``scenario``; ``params`` is the nominal model, ``plant_params`` the true vehicle."""
    seeds = np.asarray(scenario.seeds, dtype=np.int64)
    batch = seeds.shape
    n_ticks = int(round(scenario.duration / scenario.dt))
    model = ChannelModel(params)
    trim = model.trim
    plant = PlantSimulator(plant_params or params, scenario.model, scenario.dt,
                           scenario.substeps, SafetyLimits(wall=scenario.wall),
                           nominal_params=params)
    start_trim = (hover_trim(plant_params or params, scenario.wind)
                  if scenario.start_at_wind_trim else trim)
    start = start_trim.longitudinal_state()
    if scenario.start_upright:
        start[L.LON_PITCH] = np.pi / 2
    sp0 = scenario.setpoint.at(0.0)
    start[L.LON_X], start[L.LON_Z] = sp0[0], sp0[2]
    plant.reset(np.broadcast_to(start, batch + (6,)),
                np.broadcast_to(start_trim.actuator_state(plant_params or params),
                                batch + (4,)))
    if scenario.model == "6dof" and any(scenario.initial_roll_yaw):
        state = plant.state.copy()
        roll, yaw = scenario.initial_roll_yaw
        perturbed = (Rotation.from_quat(state[..., 6:10].reshape(-1, 4))
                     * Rotation.from_rotvec([roll, 0.0, yaw])).as_quat()
        state[..., 6:10] = perturbed.reshape(state[..., 6:10].shape)
        plant.set_state(state)
    observers: dict[str, Observer] = {
        name: make_observer(kind, model, cfg, batch) for name, (kind, cfg) in
        scenario.observers.items()}
    full_wind = np.broadcast_to(np.asarray(scenario.wind, float), batch + (3,))
    # The observers start themselves from the first measurement and the held start command
    # (x̂₃ holds that trim; with ``start_at_wind_trim`` it is the wind trim: a converged
    # start), as in the nodes and the campaign loop (stvtol_control.observers).
    controller = FlightController(model, scenario.controller, batch)
    controller.reset(np.broadcast_to([sp0[0], sp0[2]], batch + (2,)), start[L.LON_PITCH],
                     command=start_trim.command(), tilt=trim.pitch - start_trim.pitch)
    generators = [np.random.default_rng([int(s), 7]) for s in seeds.ravel()]
    lumped = LumpedDryden(scenario.lumped, seeds) if scenario.lumped is not None else None
    noise = scenario.noise
    scales = np.array([noise.pitch, noise.position, noise.position, noise.velocity, noise.gyro])

    out: dict[str, list[Array]] = {k: [] for k in ("truth", "disturbance", "command",
                                                   "unsaturated", "reference", "sliding",
                                                   "setpoint", "quaternion")}
    est: dict[str, list[Array]] = {k: [] for k in observers}
    dist_est: dict[str, list[Array]] = {k: [] for k in observers}
    previous_command = np.broadcast_to(start_trim.command(), batch + (4,)).copy()
    diverged = None
    outcome = Outcome.COMPLETED
    for k in range(n_ticks):
        t = k * scenario.dt
        ramp = 1.0 if scenario.wind_ramp_time <= 0.0 else min(1.0, t / scenario.wind_ramp_time)
        wind = ramp * full_wind
        ground_truth = plant.ground_truth()
        if scenario.wall is not None and np.any(scenario.wall.past(ground_truth.position) >= 0):
            stop = plant.check(ground_truth)
            if stop is not None:
                diverged, outcome = stop.reason, stop.outcome
                break
        truth = ground_truth.longitudinal
        draws = np.stack([g.standard_normal(5) for g in generators]).reshape(batch + (5,))
        noisy = draws * scales
        y = np.stack([truth[..., L.LON_PITCH] + noisy[..., 0],
                      truth[..., L.LON_Z] + noisy[..., 1]], axis=-1)
        horizontal = np.stack([truth[..., L.LON_X] + noisy[..., 2],
                               truth[..., L.LON_U] + noisy[..., 3]], axis=-1)
        w_meas = truth[..., L.LON_W] + noisy[..., 3]
        q_meas = truth[..., L.LON_PITCH_RATE] + noisy[..., 4]
        u_prev = longitudinal_of(previous_command)
        for name, observer in observers.items():
            x_hat, d_hat = observer.update(y, u_prev, scenario.dt, horizontal,
                                           rates=np.stack([q_meas, w_meas], axis=-1))
            est[name].append(x_hat)
            dist_est[name].append(d_hat)
        setpoint = scenario.setpoint.at(t)
        sp = np.broadcast_to(setpoint[[0, 2]], batch + (2,))
        driver = observers.get(scenario.driver)
        inputs = ControllerInputs(
            setpoint=sp, position=np.stack([horizontal[..., 0], y[..., 1]], axis=-1),
            velocity=np.stack([horizontal[..., 1], w_meas], axis=-1), pitch=y[..., 0],
            pitch_rate=q_meas,
            estimate=None if driver is None else driver.estimate,
            disturbance=None if driver is None else driver.disturbance,
            quaternion=ground_truth.quaternion if scenario.model == "6dof" else None,
            body_rates=ground_truth.body_rates if scenario.model == "6dof" else None)
        output = controller.step(inputs)
        command = output.command
        d_lumped = np.zeros(batch + (3,))
        if lumped is not None:
            dq_dw = lumped.value
            d_lumped[..., L.D_W] = dq_dw[..., 1]
            d_lumped[..., L.D_Q] = dq_dw[..., 0]
        if scenario.injected is not None:
            d_lumped = d_lumped + np.broadcast_to(scenario.injected(t), batch + (3,))
        true_d = plant.true_disturbance(command, wind, d_lumped)
        out["truth"].append(truth)
        out["disturbance"].append(np.stack([true_d[..., L.D_Q], true_d[..., L.D_W]], axis=-1))
        out["command"].append(command)
        out["unsaturated"].append(output.longitudinal_unsaturated)
        out["reference"].append(output.reference)
        out["sliding"].append(output.sliding)
        out["setpoint"].append(sp)
        out["quaternion"].append(ground_truth.quaternion)
        plant.step(command, wind, d_lumped)
        if lumped is not None:
            lumped.step(scenario.dt)
        previous_command = command
        if k % DIVERGENCE_CHECK_EVERY == 0 or k == n_ticks - 1:
            stop = plant.check()
            if stop is not None:
                diverged, outcome = stop.reason, stop.outcome
                break
    return RunResult(
        time=np.arange(len(out["truth"])) * scenario.dt,
        **{k: np.asarray(v) for k, v in out.items()},
        estimates={k: np.asarray(v) for k, v in est.items()},
        disturbance_estimates={k: np.asarray(v) for k, v in dist_est.items()},
        diverged=diverged,
        outcome=outcome,
    )


def estimation_rmse(result: RunResult, name: str, skip: float = 1.0) -> dict[str, Array]:
    """Per-row RMSE of d̂_q, d̂_w, q̂, ŵ, θ̂, ẑ against the truth after ``skip`` seconds."""
    start = int(round(skip / (result.time[1] - result.time[0]))) if len(result.time) > 1 else 0
    x = result.estimates[name][start:]
    d = result.disturbance_estimates[name][start:]
    truth = result.truth[start:]
    true_d = result.disturbance[start:]

    def rmse(a: Array, b: Array) -> Array:
        return np.sqrt(np.mean((a - b) ** 2, axis=0))

    return {
        "d_q": rmse(d[..., 0], true_d[..., 0]),
        "d_w": rmse(d[..., 1], true_d[..., 1]),
        "q": rmse(x[..., 2], truth[..., L.LON_PITCH_RATE]),
        "w": rmse(x[..., 3], truth[..., L.LON_W]),
        "theta": rmse(x[..., 0], truth[..., L.LON_PITCH]),
        "z": rmse(x[..., 1], truth[..., L.LON_Z]),
    }
