"""The graph's lockstep tick on the project's batched cores, with loop-breaking points.

:class:`GraphLoop` reproduces, per batch row, one 5 ms tick of the ROS graph in steady wind
(the order of ``stvtol_campaign.loop``, docs/design.md §4), noise-free:

1. plant ground truth at t_k (:class:`~stvtol_dynamics.simulator.PlantSimulator`); the gyro
   reads the true pitch rate (IMU noise and bias zero);
2. mocap emulator (:class:`~stvtol_mocap_bridge.emulator_core.MocapEmulator`, noise zero)
   captures t_k and releases the capture of tick k − ``latency_ticks``; the bridge's estimator
   (:class:`~stvtol_mocap_bridge.batch_estimator.BatchPoseEstimator`) gives the odometry:
   measured pose, constant-velocity Kalman velocity;
3. observer (``make_observer``) updates with y = (θ, z) of the odometry, the previous published
   command and (x, u) of the odometry;
4. controller (:class:`~stvtol_control.controller.FlightController`): ESMC on the observer's
   (x̂, d̂) or PID on the odometry and the gyro, sharing the horizontal loop;
5. plant integrates to t_{k+1} (RK4, ``substeps``, command held) in the row's steady wind.

Loop-breaking: with ``closed = False`` the loop is cut at three points at once, inputs
``break_value[:, i]`` and outputs ``output[:, i]`` (i in ``BREAK_POINTS`` order):
``"delta"`` — the plant's servos receive the common deflection ``break_value[:, 0]`` instead of
the published δ (the observer and the controller's own actuator model keep the published
command: a gain or phase error of the servos is what the margin measures; the differential
part, zero in the longitudinal loop, is kept); ``"throttle"`` — the same for the motors'
common throttle σ_T; ``"theta_d"`` — the pitch prefilter receives ``break_value[:, 2]`` instead
of the horizontal loop's pitch demand θ_d. ``output`` holds the three signals as the loop
computed them this tick (published mean δ, published mean σ_T, θ_d). ``closed = True`` (the
default) is the unbroken loop (``output`` still recorded); closing every cut,
``break_value = output``, gives the same tick.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from stvtol_control.allocation import ActuatorLimits, longitudinal_of
from stvtol_control.controller import ControllerConfig, ControllerInputs, FlightController
from stvtol_control.esmc import EsmcGains
from stvtol_control.model import ChannelModel
from stvtol_control.observers import ObserverConfig, make_observer
from stvtol_control.position_loop import PositionLoopGains
from stvtol_dynamics import layout as L
from stvtol_dynamics.parameters import VehicleParameters
from stvtol_dynamics.simulator import PlantSimulator
from stvtol_dynamics.trim import HoverTrim
from stvtol_mocap_bridge.batch_estimator import BatchPoseEstimator
from stvtol_mocap_bridge.emulator_core import EmulatorConfig, MocapEmulator
from stvtol_mocap_bridge.pose_estimator import EstimatorConfig

Array = NDArray[np.float64]

BREAK_POINTS = ("delta", "throttle", "theta_d")

#: Ticks the mocap chain is fed the trim pose before the loop starts: the bridge's Kalman
#: covariances, which do not depend on the data, settle to 1e-16 (relative) in ≈ 75 ticks.
MOCAP_PRIMING_TICKS = 100


@dataclass(frozen=True)
class LoopSettings:
    """What the node defaults and ``paper_fawg_hover`` configure (units in the names)."""

    law: str = "esmc"
    observer_kind: str = "scfo"
    dt: float = 0.005
    substeps: int = 5
    latency_ticks: int = 1
    observer_omega: float = 30.0
    observer_actuator_model: bool = True
    esmc: EsmcGains = field(default_factory=EsmcGains)
    position: PositionLoopGains = field(default_factory=PositionLoopGains)
    min_throttle: float = 0.05
    estimator: EstimatorConfig = field(default_factory=EstimatorConfig)
    #: τ_f [s] of both laws' actuator lead (0: off), the thrust-vector feed-forward and the
    #: PID's altitude-rate source (``ControllerConfig``).
    actuator_lead_time: float = 0.01
    thrust_feedforward: bool = True
    pid_vertical_rate: str = "observer"

    @classmethod
    def study_law(cls) -> LoopSettings:
        """The laws as the study states them, without the loop-shaping rules of
        docs/design.md §8: ESMC on x̂ with d̂ compensated raw, PID on the measured rates with
        its integral pole at λ/4, no actuator lead, no thrust-vector feed-forward, ω_o = 20."""
        return cls(observer_omega=20.0, actuator_lead_time=0.0, thrust_feedforward=False,
                   pid_vertical_rate="odometry",
                   esmc=EsmcGains(integral_ratio=0.25, disturbance_ratio=0.0,
                                  pitch_rate="estimate"))

    def controller_config(self, params: VehicleParameters) -> ControllerConfig:
        """The controller node's core configuration (``controller_node``)."""
        return ControllerConfig(
            law=self.law, dt=self.dt, esmc=self.esmc,
            position=PositionLoopGains(self.position.k_x, self.position.k_u, self.position.k_i,
                                       self.position.tilt_limit, params.gravity),
            limits=ActuatorLimits(params.servo_max_deflection, self.min_throttle),
            actuator_lead_time=self.actuator_lead_time,
            thrust_feedforward=self.thrust_feedforward,
            pid_vertical_rate=self.pid_vertical_rate)

    def observer_config(self) -> ObserverConfig:
        """The observer node's configuration."""
        return ObserverConfig(omega=self.observer_omega, dt=self.dt,
                              actuator_model=self.observer_actuator_model)


class GraphLoop:
    """B rows of the noise-free lockstep loop, each at its own trim and steady wind."""

    def __init__(self, params: VehicleParameters, trims: list[HoverTrim], settings: LoopSettings,
                 model: ChannelModel | None = None,
                 priming_ticks: int = MOCAP_PRIMING_TICKS) -> None:
        batch = len(trims)
        if batch < 1:
            raise ValueError("GraphLoop needs at least one trim")
        self.settings = settings
        self.closed = True
        self.limits = (params.servo_max_deflection, 1.0)
        self.batch = batch
        self.period_ns = round(settings.dt * 1e9)
        self.tick = 0
        self.wind = np.array([t.wind_ned for t in trims], dtype=float)
        self.model = model or ChannelModel(params)
        nominal_trim = self.model.trim
        # -- plant at the trims --------------------------------------------------------------
        self.plant = PlantSimulator(params, "3dof", settings.dt, settings.substeps)
        self.plant.reset(np.array([t.longitudinal_state(0.0, -1.0) for t in trims]),
                         np.array([t.actuator_state(params) for t in trims]))
        commands = np.array([t.command() for t in trims])
        # -- mocap chain, primed with the trim pose -------------------------------------------
        self.emulator = MocapEmulator(
            EmulatorConfig(frame=settings.estimator.frame, latency_ticks=settings.latency_ticks,
                           position_noise_m=0.0, attitude_noise_rad=0.0), list(range(batch)))
        self.bridge = BatchPoseEstimator(settings.estimator, batch)
        truth = self.plant.ground_truth()
        for _ in range(priming_ticks):
            self._odometry(truth)
            self.tick += 1
        # -- observer, converged at the trim (its start from the first measurement) ----------
        start = self.plant.state[:, : L.LON_RIGID_SIZE]
        self.observer = make_observer(settings.observer_kind, self.model,
                                      settings.observer_config(), (batch,))
        self.observer.reset(start[:, [L.LON_PITCH, L.LON_Z]],
                            horizontal=start[:, [L.LON_X, L.LON_U]])
        d = self.plant.true_disturbance(commands, self.wind, np.zeros((batch, 3)))
        self.observer.z[..., 2, :] += np.stack([d[..., L.D_Q], d[..., L.D_W]], axis=-1)
        self.observer.actuators.reset(longitudinal_of(commands))
        # -- controller: references at the trim, outer integrator holding the tilt ------------
        self.controller = FlightController(self.model, settings.controller_config(params),
                                           (batch,))
        self.controller.reset(start[:, [L.LON_X, L.LON_Z]], start[:, L.LON_PITCH],
                              command=commands,
                              tilt=nominal_trim.pitch - start[:, L.LON_PITCH])
        # the ESMC's disturbance low-pass holds the converged external disturbance
        self.controller.shaping[:, 0] = d[..., L.D_Q]
        self.controller.shaping[:, 1] = d[..., L.D_W]
        self.setpoint = start[:, [L.LON_X, L.LON_Z]].copy()
        if self.controller.law == "pid":
            # The PID's integrators take the trim over bumplessly (the controller's own
            # law-switching rule: ∫e chosen so that the PID's output is the trim command).
            self.controller.law = "esmc"
            self.controller.set_law("pid", ControllerInputs(
                setpoint=self.setpoint, position=start[:, [L.LON_X, L.LON_Z]],
                velocity=np.zeros((batch, 2)), pitch=start[:, L.LON_PITCH],
                pitch_rate=np.zeros(batch)))
        self.published = commands.copy()
        # -- the break points ------------------------------------------------------------------
        self.break_value = np.column_stack([longitudinal_of(commands), start[:, L.LON_PITCH]])
        self.output = self.break_value.copy()

    def _odometry(self, truth: Any) -> tuple[Array, Array, Array, Array] | None:
        """Emulator capture of this tick → bridge; the newest odometry (position NED [m],
        pitch [rad], velocity NED [m/s], body rates [rad/s]) or None when nothing was
        released."""
        quaternion = truth.quaternion / np.linalg.norm(truth.quaternion, axis=-1, keepdims=True)
        newest = None
        for capture in self.emulator.step(self.tick, self.tick * self.period_ns,
                                          truth.position, quaternion):
            update = self.bridge.update(capture.stamp_ns, capture.position,
                                        capture.quaternion_xyzw, capture.delivered)
            q = update.quaternion_frd_ned
            x, y, z, w = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
            # θ = atan2(−n_z, n_x) of the nose axis n = R e_x (stvtol_common.frames).
            pitch = np.arctan2(-2.0 * (x * z - w * y), 1.0 - 2.0 * (y * y + z * z))
            newest = (update.position_ned, pitch, update.velocity_ned, update.angular_rate_body)
        return newest

    def step(self) -> None:
        """One lockstep tick of every row (module docstring)."""
        batch = self.batch
        truth = self.plant.ground_truth()
        gyro_q = truth.body_rates[:, 1]
        odometry = self._odometry(truth)
        if odometry is None:
            raise RuntimeError("no odometry released this tick (rate divisor 1 expected)")
        position, pitch, velocity, rates = odometry
        y = np.stack([pitch, position[:, 2]], axis=-1)
        horizontal = np.stack([position[:, 0], velocity[:, 0]], axis=-1)
        x_hat, d_hat = self.observer.update(y, longitudinal_of(self.published),
                                            self.settings.dt, horizontal)
        esmc = self.controller.law == "esmc"
        inputs = ControllerInputs(
            setpoint=self.setpoint, position=position[:, [0, 2]], velocity=velocity[:, [0, 2]],
            # both laws get the gyro's q and the observer's estimate, as the controller node
            # wires them (each law uses what its configuration says)
            pitch=pitch, pitch_rate=gyro_q, estimate=x_hat,
            disturbance=d_hat if esmc else None)
        output = self.controller.step(
            inputs, pitch_command=None if self.closed else self.break_value[:, 2].copy())
        self.output[:, 2] = output.pitch_command
        self.published = output.command.copy()
        applied = self.published.copy()
        self.output[:, 0:2] = longitudinal_of(self.published)
        if not self.closed:
            applied[:, 0:2] += (self.break_value[:, 0] - self.output[:, 0])[:, None]
            applied[:, 2:4] += (self.break_value[:, 1] - self.output[:, 1])[:, None]
        # The plant node clamps the command into the actuator box (sanitize_command).
        deflection_limit, throttle_limit = self.limits
        applied[:, 0:2] = np.clip(applied[:, 0:2], -deflection_limit, deflection_limit)
        applied[:, 2:4] = np.clip(applied[:, 2:4], 0.0, throttle_limit)
        self.plant.step(applied, self.wind, np.zeros((batch, 3)))
        self.tick += 1
