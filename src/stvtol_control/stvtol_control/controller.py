"""The flight controller core: prefilters, outer loop, ESMC or PID, lateral hold, allocation.

One :meth:`FlightController.step` per tick (docs/design.md §8):

1. the position setpoint (x_d, z_d) passes the position prefilter → (x_r, u_r), (z_r, w_r, ẇ_r);
2. the shared horizontal loop gives θ_d, which the pitch prefilter turns into (θ_r, q_r, q̇_r);
3. ``law`` = ``esmc``: ESMC on the observer estimate x̂ (q from the gyro by default) and d̂
   (its external part low-passed); ``pid``: the PID cascade on the measurement (θ, q from the
   gyro, z; w from the observer's ŵ by default), both with B evaluated where the vehicle is,
   and both with the actuator lead and the thrust-vector feed-forward of the loop shaping
   (docs/design.md §8);
4. roll/yaw hold (6-DOF only, when an attitude quaternion is given): φ_r = 0 and ψ_r = 0, or
   ψ_r from the lateral position loop when the lateral position (y, v_y) is given too
   (:mod:`stvtol_control.lateral`);
5. allocation with saturation that protects the longitudinal channel.

The horizontal pair (x, u) always comes from the measurement, for both laws, so the outer loop
sees the same inputs whichever inner law runs. Batch-ready: every array has a leading batch
shape.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, field
from operator import is_

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_common.compiled import Specialised
from stvtol_control.actuator_model import ActuatorModel
from stvtol_control.allocation import ActuatorLimits
from stvtol_control.esmc import ESMC, EsmcGains
from stvtol_control.kernels.controller import ESMC as ESMC_LAW
from stvtol_control.kernels.controller import PID as PID_LAW
from stvtol_control.kernels.controller import (
    ControllerConstants,
    controller_finish_rows,
    controller_law_rows,
)
from stvtol_control.lateral import (
    LateralGains,
    LateralPID,
    LateralPositionGains,
    LateralPositionLoop,
    check_quaternions,
    hover_lateral_input_gains,
)
from stvtol_control.model import ChannelModel, full_state
from stvtol_control.pid import PIDCascade, PidGains
from stvtol_control.position_loop import HorizontalPositionLoop, PositionLoopGains
from stvtol_control.reference import SecondOrderPrefilter
from stvtol_control.rows import own_state

Array = NDArray[np.float64]

CONTROL_LAWS = ("esmc", "pid")


@dataclass(frozen=True)
class ControllerConfig:
    """Everything the controller core needs; PID gains default to the bandwidth-matching rule."""

    law: str = "esmc"
    dt: float = 0.005
    esmc: EsmcGains = field(default_factory=EsmcGains)
    pid: PidGains | None = None
    position: PositionLoopGains = field(default_factory=PositionLoopGains)
    lateral: LateralGains = field(default_factory=LateralGains)
    #: The y loop (6-DOF; used only when the inputs carry ``lateral_position``).
    lateral_position: LateralPositionGains = field(default_factory=LateralPositionGains)
    limits: ActuatorLimits = field(default_factory=ActuatorLimits)
    position_prefilter_omega: float = 4.0  # [rad/s] for x and z
    pitch_prefilter_omega: float = 15.0  # [rad/s]
    #: ESMC linearises about the modelled actuator state (True) or the last command (False).
    actuator_model: bool = True
    #: τ_f [s]: both laws lead each actuator's command so that the modelled actuator moves as a
    #: first-order lag of τ_f (docs/design.md §8); 0: off. Needs the actuator model.
    actuator_lead_time: float = 0.01
    #: Thrust-vector feed-forward in the shared horizontal loop (docs/design.md §8).
    thrust_feedforward: bool = True
    #: The w in the PID's altitude derivative: "observer" (the observer's ŵ) or "odometry"
    #: (the bridge's filtered mocap velocity).
    pid_vertical_rate: str = "observer"

    def __post_init__(self) -> None:
        if self.law not in CONTROL_LAWS:
            raise ValueError(f"control law '{self.law}' is not one of {list(CONTROL_LAWS)}")
        if not self.dt > 0.0:
            raise ValueError(f"controller period {self.dt} s must be > 0")
        if not (np.isfinite(self.actuator_lead_time) and self.actuator_lead_time >= 0.0):
            raise ValueError(f"actuator lead time {self.actuator_lead_time} s must be ≥ 0")
        if self.pid_vertical_rate not in ("observer", "odometry"):
            raise ValueError(f"PID vertical rate '{self.pid_vertical_rate}' is not observer or "
                             "odometry")
        if self.actuator_lead_time > 0.0 and not self.actuator_model:
            raise ValueError("the actuator lead needs the actuator model (actuator_model: true)")

    @property
    def pid_gains(self) -> PidGains:
        """The PID gains in force (explicit, or matched to the ESMC's bandwidth)."""
        return self.pid if self.pid is not None else PidGains.matched_to(self.esmc)


@dataclass(frozen=True)
class ControllerInputs:
    """One tick's inputs (arrays with the batch shape in front).

    ``position`` (x, z) [m] and ``velocity`` (u, w) [m/s] NED, ``pitch`` θ [rad] and
    ``pitch_rate`` q [rad/s] are the measurement; ``estimate`` (θ̂, ẑ, q̂, ŵ) and
    ``disturbance`` (d̂_q, d̂_w) come from the observer (ESMC only); ``quaternion`` (x, y, z, w)
    and ``body_rates`` (p, q, r) [rad/s] enable the roll/yaw hold; ``lateral_position``
    (y [m], v_y [m/s], NED, measured) with ``lateral_setpoint`` y_d [m] (default 0) add the
    lateral position loop (ψ_r ≠ 0).
    """

    setpoint: ArrayLike
    position: ArrayLike
    velocity: ArrayLike
    pitch: ArrayLike
    pitch_rate: ArrayLike
    estimate: ArrayLike | None = None
    disturbance: ArrayLike | None = None
    quaternion: ArrayLike | None = None
    body_rates: ArrayLike | None = None
    lateral_position: ArrayLike | None = None
    lateral_setpoint: ArrayLike | None = None


@dataclass(frozen=True)
class ControllerOutput:
    """Command [δ_L, δ_R, σ_L, σ_R], reference (x_r, z_r, u_r, w_r, θ_r, q_r), s, saturation;
    ``lateral_reference`` (y_d [m], φ_r, ψ_r [rad]) when the roll/yaw hold ran, else None."""

    command: Array
    reference: Array
    sliding: Array
    saturated: Array
    longitudinal_unsaturated: Array
    lateral_reference: Array | None = None
    #: (..., 2) bool: δ_roll, Δσ_yaw were cut by the allocation (longitudinal priority).
    lateral_limited: Array | None = None
    #: (...) the outer loop's θ_d [rad] before the pitch prefilter.
    pitch_command: Array | None = None


def actuator_lead(tau_actuator: float, tau_target: float, dt: float) -> float:
    """g = (1 − e^(−Δt/τ_f)) / (1 − e^(−Δt/τ_a)): the command u = u_a + g (u_law − u_a)
    moves the first-order actuator model x ← u + (x − u) e^(−Δt/τ_a) by what a lag of τ_f
    would (docs/design.md §8). 1 (off) when τ_f = 0, or τ_a = 0 (an ideal actuator)."""
    if tau_target <= 0.0 or tau_actuator <= 0.0:
        return 1.0
    return (1.0 - np.exp(-dt / tau_target)) / (1.0 - np.exp(-dt / tau_actuator))


class FlightController:
    """Batch controller; see the module docstring."""

    def __init__(self, model: ChannelModel, config: ControllerConfig,
                 batch_shape: tuple[int, ...] = ()) -> None:
        self.model = model
        self.config = config
        self.batch_shape = tuple(batch_shape)
        self.law = config.law
        trim = model.trim
        self.trim_input = np.array([trim.deflection, trim.throttle])
        self.esmc = ESMC(model, config.esmc)
        self.pid = PIDCascade(config.pid_gains, self.trim_input, self.batch_shape)
        self.position_loop = HorizontalPositionLoop(config.position, trim.pitch, self.batch_shape)
        self.lateral = LateralPID(config.lateral,
                                  hover_lateral_input_gains(model.params, trim),
                                  self.batch_shape)
        self.lateral_position = LateralPositionLoop(config.lateral_position, self.batch_shape)
        # ψ_r passes the same prefilter as θ_d (noise of the measured v_y would otherwise go
        # straight into the hold's reference); the hold tracks (ψ_r, ψ̇_r).
        self.yaw_filter = SecondOrderPrefilter(
            np.full(self.batch_shape, config.pitch_prefilter_omega), config.dt,
            np.zeros(self.batch_shape))
        zeros2 = np.zeros(self.batch_shape + (2,))
        self.position_filter = SecondOrderPrefilter(
            np.full(self.batch_shape + (2,), config.position_prefilter_omega), config.dt, zeros2)
        self.pitch_filter = SecondOrderPrefilter(
            np.full(self.batch_shape, config.pitch_prefilter_omega), config.dt,
            np.full(self.batch_shape, trim.pitch))
        self.previous_input = np.broadcast_to(self.trim_input, self.batch_shape + (2,)).copy()
        params = model.params
        self.actuators = ActuatorModel(
            params.servo_time_constant if config.actuator_model else 0.0,
            params.motor_time_constant if config.actuator_model else 0.0,
            params.servo_max_rate if config.actuator_model else 1e9, config.dt,
            self.previous_input)
        self.last_command = np.broadcast_to(
            np.array([trim.deflection, trim.deflection, trim.throttle, trim.throttle]),
            self.batch_shape + (4,)).copy()
        #: (d_q, d_w) of the ESMC's disturbance low-pass and the throttle washout σ̄.
        self.shaping = np.zeros(self.batch_shape + (3,))
        self.shaping[..., 2] = trim.throttle

    def reset(self, position: ArrayLike, pitch: ArrayLike,
              command: ArrayLike | None = None, tilt: ArrayLike = 0.0) -> None:
        """Start at rest: references at (x, z) and θ, u_p from ``command``; the outer-loop
        integrator holds ``tilt`` = θ₀ − θ [rad] (a wind trim), the others start at 0."""
        shape = self.batch_shape
        self.position_filter.reset(np.broadcast_to(np.asarray(position, float), shape + (2,)))
        self.pitch_filter.reset(np.broadcast_to(np.asarray(pitch, float), shape))
        gains = self.config.position
        self.position_loop.reset(np.asarray(tilt, float) * gains.gravity / gains.k_i
                                 if gains.k_i > 0 else 0.0)
        self.pid.reset(0.0)
        self.lateral.integral = np.zeros(shape + (2,))
        self.lateral_position.reset(0.0)
        self.yaw_filter.reset(np.zeros(shape))
        if command is not None:
            self.last_command = np.broadcast_to(np.asarray(command, float), shape + (4,)).copy()
            c = self.last_command
            self.previous_input = np.stack([0.5 * (c[..., 0] + c[..., 1]),
                                            0.5 * (c[..., 2] + c[..., 3])], axis=-1)
        self.actuators.reset(self.previous_input)
        self.shaping = np.zeros(shape + (3,))
        self.shaping[..., 2] = self.previous_input[..., 1]

    def set_law(self, law: str, inputs: ControllerInputs | None = None) -> None:
        """Switch the inner law; to PID bumplessly (∫e chosen to continue the last command)."""
        if law not in CONTROL_LAWS:
            raise ValueError(f"control law '{law}' is not one of {list(CONTROL_LAWS)}")
        if law == "pid" and self.law != "pid" and inputs is not None:
            ref = self.pitch_filter.state[..., 0], self.position_filter.state[..., 1, 0]
            rate = self.pitch_filter.state[..., 1], self.position_filter.state[..., 1, 1]
            y = np.stack([np.asarray(inputs.pitch, float),
                          np.asarray(inputs.position, float)[..., 1]], axis=-1)
            ydot = np.stack([np.asarray(inputs.pitch_rate, float),
                             np.asarray(inputs.velocity, float)[..., 1]], axis=-1)
            gain = self._pid_input_gain(inputs)
            self.pid.bumpless_from(self.previous_input, y, ydot, np.stack(ref, -1),
                                   np.stack(rate, -1), gain)
        self.law = law

    def _measured_state(self, inputs: ControllerInputs) -> Array:
        position = np.asarray(inputs.position, float)
        velocity = np.asarray(inputs.velocity, float)
        x1 = np.stack([np.asarray(inputs.pitch, float), position[..., 1]], axis=-1)
        x2 = np.stack([np.asarray(inputs.pitch_rate, float), velocity[..., 1]], axis=-1)
        horizontal = np.stack([position[..., 0], velocity[..., 0]], axis=-1)
        return full_state(x1, x2, horizontal)

    def _pid_input_gain(self, inputs: ControllerInputs) -> Array:
        b = self.model.input_matrix(self._measured_state(inputs),
                                    self.model.interior_input(self.previous_input))
        gain = np.stack([b[..., 0, 0], b[..., 1, 1]], axis=-1)
        # Keep the scheduled gain away from zero (sign kept): the PID never divides by ~0.
        floor = 0.1 * np.abs(self._hover_gain())
        return np.where(np.abs(gain) < floor, np.sign(self._hover_gain()) * floor, gain)

    def _hover_gain(self) -> Array:
        if not hasattr(self, "_hover_gain_cache"):
            b = self.model.input_matrix(full_state(self.model.hover_x1, np.zeros(2)),
                                        self.trim_input)
            self._hover_gain_cache = np.array([b[0, 0], b[1, 1]])
        return self._hover_gain_cache

    @property
    def _constants(self) -> ControllerConstants:
        if not hasattr(self, "_constants_cache"):
            hover = self._hover_gain()
            config = self.config
            params = self.model.params
            dt = float(config.dt)
            lead = [actuator_lead(tau, config.actuator_lead_time, dt)
                    for tau in (params.servo_time_constant, params.motor_time_constant)]
            omega_d = config.esmc.disturbance_ratio * np.asarray(config.esmc.lam, float)
            decay = np.exp(-omega_d * dt) if config.esmc.disturbance_ratio > 0.0 \
                else np.zeros(2)
            omega_x = config.position.k_i ** (1.0 / 3.0) if config.position.k_i > 0 else 0.0
            self._constants_cache = ControllerConstants(
                dt, float(hover[0]), float(hover[1]),
                int(self.lateral_position.gains.enabled), float(lead[0]), float(lead[1]),
                float(decay[0]), float(decay[1]), int(config.esmc.pitch_rate == "measured"),
                int(config.thrust_feedforward), float(np.exp(-omega_x * dt)),
                int(config.pid_vertical_rate == "observer"))
        return self._constants_cache

    def kernel_arguments(self) -> tuple[tuple, tuple, tuple, tuple]:
        """What :meth:`step` hands the two kernels besides the tick's inputs and outputs:
        (law constants, law state arrays, finish constants, finish state arrays) for
        :func:`~stvtol_control.kernels.controller.controller_law_rows` and
        :func:`~stvtol_control.kernels.controller.controller_finish_rows`. The state arrays
        are the controller's own (C-contiguous, updated in place by the kernels); the batch
        engine (``stvtol_campaign.engine``) steps the controller through them."""
        shape = self.batch_shape
        law = ESMC_LAW if self.law == "esmc" else PID_LAW
        k = self._constants
        position_filter, pitch_filter = self.position_filter, self.pitch_filter
        position_filter.state = own_state(position_filter.state, shape + (2, 2))
        pitch_filter.state = own_state(pitch_filter.state, shape + (2,))
        self.position_loop.integral = own_state(self.position_loop.integral, shape)
        pid = self.pid
        pid.integral = own_state(pid.integral, shape + (2,))
        self.previous_input = own_state(self.previous_input, shape + (2,))
        yaw_filter = self.yaw_filter
        yaw_filter.state = own_state(yaw_filter.state, shape + (2,))
        self.lateral.integral = own_state(self.lateral.integral, shape + (2,))
        self.shaping = own_state(self.shaping, shape + (3,))
        loop = self.lateral_position.loop
        loop.integral = own_state(loop.integral, shape)
        law_prefix = (self.model.constants, self.esmc.constants, pid.constants,
                      self.position_loop.constants, k, law)
        law_states = (
            position_filter._phi_rows, position_filter._gamma_rows, position_filter._omega_rows,
            position_filter.state.reshape(-1, 2), pitch_filter._phi_rows,
            pitch_filter._gamma_rows, pitch_filter._omega_rows, pitch_filter.state.reshape(-1, 2),
            self.position_loop.integral.reshape(-1), pid.integral.reshape(-1, 2),
            pid._last_saturated.reshape(-1, 2), pid._last_direction.reshape(-1, 2),
            self.previous_input.reshape(-1, 2), self.actuators.state.reshape(-1, 2),
            self.shaping.reshape(-1, 3))
        finish_prefix = (self.lateral.constants, loop.constants, self.config.limits.constants,
                         self.actuators.constants, k, law)
        finish_states = (
            yaw_filter._phi_rows, yaw_filter._gamma_rows, yaw_filter._omega_rows,
            yaw_filter.state.reshape(-1, 2), self.lateral.integral.reshape(-1, 2),
            loop.integral.reshape(-1), pid._last_saturated.reshape(-1, 2),
            pid._last_direction.reshape(-1, 2))
        return law_prefix, law_states, finish_prefix, finish_states

    def _argument_sources(self) -> tuple:
        """Every object :meth:`kernel_arguments` builds its tuples from (law, batch shape, the
        parts, their state arrays): the prepared calls are valid while each is the same object."""
        pid, loop = self.pid, self.lateral_position.loop
        position_filter, pitch_filter, yaw_filter = (self.position_filter, self.pitch_filter,
                                                     self.yaw_filter)
        actuators = self.actuators
        return (self.law, self.batch_shape, self.model, self.esmc, self.config, position_filter,
                position_filter.state, pitch_filter, pitch_filter.state, self.position_loop,
                self.position_loop.integral, pid, pid.integral, pid._last_saturated,
                pid._last_direction, self.previous_input, actuators, actuators.state,
                self.shaping, yaw_filter, yaw_filter.state, self.lateral, self.lateral.integral,
                self.lateral_position, loop, loop.integral)

    def _prepared(self) -> _PreparedCalls:
        """This controller's prepared kernel calls, rebuilt when any of
        :meth:`_argument_sources` was replaced (reset, law switch, an assignment from outside)."""
        prepared = _PREPARED.get(self)
        if prepared is None or not all(map(is_, self._argument_sources(), prepared.sources)):
            prepared = _PreparedCalls(self)
            _PREPARED[self] = prepared
        return prepared

    def step(self, inputs: ControllerInputs, integrate: bool = True,
             pitch_command: ArrayLike | None = None) -> ControllerOutput:
        """One tick; ``integrate=False`` freezes the integrators (stale inputs);
        ``pitch_command`` [rad], when given, is what the pitch prefilter receives instead of the
        outer loop's θ_d (loop breaking, :mod:`stvtol_control.envelope_loop`). The arithmetic
        is :func:`stvtol_control.kernels.controller.controller_law_rows` and
        :func:`~stvtol_control.kernels.controller.controller_finish_rows`; between them the
        ESMC's B and the attitude are checked (errors raised here). The saturated (δ, σ_T)
        is written into :attr:`previous_input` in place."""
        shape = self.batch_shape
        esmc = self.law == "esmc"
        estimate, disturbance = inputs.estimate, inputs.disturbance
        if esmc and (estimate is None or disturbance is None):
            raise ValueError("ESMC needs the observer estimate and disturbance")
        if not esmc and self.config.pid_vertical_rate == "observer" and estimate is None:
            raise ValueError("the PID's altitude derivative needs the observer estimate "
                             "(pid_vertical_rate: observer)")
        flag = int(integrate)
        run = self._prepared()
        rows = run.rows
        theta_d = np.empty(rows)  # without a pitch command every entry is the kernel's θ_d
        if pitch_command is not None:
            theta_d.reshape(shape)[...] = pitch_command
        run.setpoint[...] = inputs.setpoint
        run.position[...] = inputs.position
        run.velocity[...] = inputs.velocity
        run.pitch[...] = inputs.pitch
        run.pitch_rate[...] = inputs.pitch_rate
        run.fill(_ESTIMATE, estimate)
        run.fill(_DISTURBANCE, disturbance if esmc else None)
        u_lon = np.empty((rows, 2))
        sliding = np.empty((rows, 2))
        reference = np.empty((rows, 6))
        check = run.check
        arguments = (*run.law_head, flag, *run.law_middle, int(pitch_command is not None),
                     theta_d, u_lon, sliding, reference, check)
        run.law(*arguments)
        if esmc:
            self.esmc.check(check)
        has_lateral = inputs.quaternion is not None and inputs.body_rates is not None
        has_position = has_lateral and inputs.lateral_position is not None
        run.fill(_QUATERNION, inputs.quaternion if has_lateral else None)
        if has_lateral:
            check_quaternions(run.quaternion)
        run.fill(_BODY_RATES, inputs.body_rates if has_lateral else None)
        run.fill(_LATERAL_POSITION, inputs.lateral_position if has_position else None)
        run.fill(_LATERAL_SETPOINT, inputs.lateral_setpoint)
        command = np.empty((rows, 4))
        lateral_reference = np.zeros((rows, 3)) if has_lateral else run.no_lateral_reference
        arguments = (*run.finish_head, flag, int(has_lateral), int(has_position),
                     *run.finish_middle, u_lon, run.actuators, command, run.previous_input,
                     run.flags, lateral_reference)
        run.finish(*arguments)
        command = command.reshape(shape + (4,))
        self.last_command = command
        cut = (run.flags != 0.0).reshape(shape + (4,))
        return ControllerOutput(command.copy(), reference.reshape(shape + (6,)),
                                sliding.reshape(shape + (2,)), cut[..., :2],
                                u_lon.reshape(shape + (2,)),
                                lateral_reference.reshape(shape + (3,)) if has_lateral else None,
                                cut[..., 2:], theta_d.reshape(shape))


#: The optional inputs' buffers (:class:`_PreparedCalls`) and the value each holds when the
#: input is not given (what the kernels received as that input's default).
_ESTIMATE, _DISTURBANCE, _QUATERNION, _BODY_RATES, _LATERAL_POSITION, _LATERAL_SETPOINT = range(6)
_DEFAULTS = (0.0, 0.0, 1.0, 0.0, 0.0, 0.0)


class _PreparedCalls:
    """The kernels' arguments of one controller, built once (:meth:`FlightController.
    kernel_arguments`), with the tick's input buffers and the compiled specialisations of both
    kernels. Valid while its ``sources`` are the controller's (:meth:`FlightController.
    _prepared`); every per-tick array :meth:`FlightController.step` passes is a fresh
    C-contiguous float64 array of the same shape as here, so the types stay those resolved."""

    def __init__(self, controller: FlightController) -> None:
        shape = controller.batch_shape
        rows = math.prod(shape)
        self.rows = rows
        law_prefix, law_states, finish_prefix, finish_states = controller.kernel_arguments()
        self.sources = controller._argument_sources()
        inputs = [np.zeros((rows, width)) for width in (2, 2, 2)]
        inputs += [np.zeros(rows), np.zeros(rows)]
        #: The optional inputs' (N, n) buffers, holding their defaults until given.
        self.optional = [np.full((rows, 4), 0.0), np.full((rows, 2), 0.0),
                         np.full((rows, 4), 1.0), np.full((rows, 3), 0.0),
                         np.full((rows, 2), 0.0), np.full(rows, 0.0)]
        views = [a.reshape(shape + a.shape[1:]) for a in inputs]
        self.setpoint, self.position, self.velocity, self.pitch, self.pitch_rate = views
        self._views = [a.reshape(shape + a.shape[1:]) for a in self.optional]
        self._given = [False] * len(self.optional)
        self.quaternion = self.optional[_QUATERNION]
        self.check = np.empty((rows, 2))
        self.flags = np.empty((rows, 4))
        self.no_lateral_reference = np.zeros((rows, 3))
        self.actuators = law_states[13]
        self.previous_input = law_states[12]
        self.law_head = law_prefix
        self.law_middle = (*inputs, self.optional[_ESTIMATE], self.optional[_DISTURBANCE],
                           *law_states)
        self.finish_head = finish_prefix
        self.finish_middle = (self.optional[_QUATERNION], self.optional[_BODY_RATES],
                              self.optional[_LATERAL_POSITION], self.optional[_LATERAL_SETPOINT],
                              *finish_states)
        #: Both kernels, through the specialisation of these arguments' types (the parameter
        #: namedtuples are typed in Python on every call through the dispatcher).
        self.law = Specialised(controller_law_rows)
        self.finish = Specialised(controller_finish_rows)

    def fill(self, index: int, value: ArrayLike | None) -> None:
        """Optional input ``index`` ← ``value`` (broadcast to the batch), or its default when
        None (written only when the buffer holds an earlier value)."""
        if value is not None:
            self._given[index] = True
            self._views[index][...] = value
        elif self._given[index]:
            self._views[index][...] = _DEFAULTS[index]
            self._given[index] = False


#: Each controller's prepared calls. Kept beside the controllers, not on them: they hold views
#: of a controller's state arrays, which a copy (``copy.deepcopy`` copies a view as an array
#: of its own) or the envelope's state discovery (:mod:`stvtol_control.envelope_state`) must
#: not take for its states; a copy prepares its own.
_PREPARED: weakref.WeakKeyDictionary[FlightController, _PreparedCalls] = \
    weakref.WeakKeyDictionary()
