"""The plant core: one (or a batch of) simulated ST-VTOL(s) stepped at the control rate.

Owns the model state, applies a validated actuator command with zero-order hold over the
control period (RK4 substeps at the physics rate, docs/design.md §4), computes the true lumped
disturbance d = (actual acceleration) − (nominal-model acceleration with the commanded inputs)
(docs/design.md §5), the ground-truth outputs and the checks that end a run. No ROS in here: the
``plant`` node, the batch simulator and the tests all drive this class.

**Run outcomes** (:class:`Outcome`, in plain words like RotorPy's ``ExitStatus``): a run
*completed* its duration, *diverged* (non-finite state, ground impact, attitude runaway,
leaving the flight volume — the reason says which), *hit the wind wall* (crossed the plane of
the fan-array wind generator's wall, :class:`WindWall`), *failed* (the graph or the inputs, not
the vehicle) or was *interrupted*. :meth:`PlantSimulator.check` returns the outcome with its
reason; :meth:`PlantSimulator.divergence` the reason alone; :meth:`Outcome.of_reason` reads the
outcome back from a plant's reason text (a process's last log line).

A single run (1-D state, the plant node's case) and a batch (state (B, n), the batch loop's)
go through the same compiled rows kernels (:mod:`stvtol_dynamics.kernels`: a run is a batch of
one), so batch row i equals the same run alone bit for bit. The derivative at the tick state is
evaluated once for the disturbance truth and reused as RK4's first stage (``rate``
arguments). :meth:`PlantSimulator.row_stops` gives each row's :class:`RunStop`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_dynamics import kernels as K
from stvtol_dynamics import layout as L
from stvtol_dynamics.integrator import rk4_step
from stvtol_dynamics.longitudinal import LongitudinalModel
from stvtol_dynamics.nominal import NominalLongitudinalModel
from stvtol_dynamics.parameters import VehicleParameters
from stvtol_dynamics.rows import as_rows, from_rows
from stvtol_dynamics.six_dof import SixDofModel

Array = NDArray[np.float64]

MODELS = {"3dof": LongitudinalModel, "6dof": SixDofModel}


#: The words every wind-wall reason starts with (and the :class:`Outcome` value).
HIT_WIND_WALL = "hit the wind wall"
#: What the plant node puts before a reason that ends the run for the vehicle's sake.
RUN_STOPPED = "run stopped, "


class Outcome(StrEnum):
    """How a run ended, in plain words (the value is what reports print)."""

    COMPLETED = "completed"
    DIVERGED = "diverged"
    HIT_WIND_WALL = HIT_WIND_WALL
    FAILED = "failed"
    INTERRUPTED = "interrupted"

    @classmethod
    def of_reason(cls, reason: str | None, status: int = 1) -> Outcome:
        """The outcome of a run that ended with exit ``status`` (0 completed, 130
        interrupted) and ``reason`` (a :meth:`PlantSimulator.check` reason, bare or as the
        plant node words it: ``plant: run stopped, <reason>``); any other reason: failed."""
        if status == 0:
            return cls.COMPLETED
        if status == 130:
            return cls.INTERRUPTED
        text = reason or ""
        if HIT_WIND_WALL in text:
            return cls.HIT_WIND_WALL
        if RUN_STOPPED in text or text.startswith(DIVERGENCE_PREFIXES):
            return cls.DIVERGED
        return cls.FAILED

    @property
    def ended_by_vehicle(self) -> bool:
        """Diverged or hit the wind wall: the flight, not the software, ended the run."""
        return self in (Outcome.DIVERGED, Outcome.HIT_WIND_WALL)


#: How the divergence reasons of :meth:`PlantSimulator.check` begin.
DIVERGENCE_PREFIXES = ("state became non-finite", "ground impact", "vehicle left the",
                       "attitude runaway")


@dataclass(frozen=True)
class WindWall:
    """The fan-array wind generator's wall as a vertical plane the vehicle must not cross.

    The wall is the plane x_w = ``x`` of the FAWG's wall frame, which is NED turned by
    ``azimuth_deg`` = β about the vertical through the origin (``stvtol_wind.fawg_geometry``:
    ``wall_center_ned[0]`` and ``wall_azimuth_deg``). In NED: outward normal n = (cos β, sin β,
    0) (from the vehicle's side towards the wall), point x·n; a position p has crossed it when
    n·p ≥ x. The plane is unbounded (the fans' frame and the room's wall continue beyond the
    1.2 m fan area), and it is the vehicle's reference point that must not cross it.
    """

    x: float = 1.5  # [m] distance of the plane from the NED origin along n
    azimuth_deg: float = 0.0  # [deg] β, clockwise from north

    def __post_init__(self) -> None:
        if not math.isfinite(self.x) or not math.isfinite(self.azimuth_deg):
            raise ValueError(f"wind wall x={self.x!r} m, azimuth={self.azimuth_deg!r}° must be "
                             "finite")
        if not -360.0 <= self.azimuth_deg <= 360.0:
            raise ValueError(f"wind wall azimuth {self.azimuth_deg!r}° is not in [-360, 360]")

    @property
    def normal(self) -> tuple[float, float, float]:
        """Outward unit normal n (NED)."""
        angle = math.radians(self.azimuth_deg)
        return (math.cos(angle), math.sin(angle), 0.0)

    @property
    def point(self) -> tuple[float, float, float]:
        """The point of the plane nearest the origin, x·n (NED) [m]."""
        n = self.normal
        return (self.x * n[0], self.x * n[1], 0.0)

    def past(self, position: ArrayLike) -> Array | float:
        """Signed distance n·p − x [m] of NED positions (..., 3) past the plane (≥ 0: hit)."""
        p = np.asarray(position, dtype=float)
        n = self.normal
        return p[..., 0] * n[0] + p[..., 1] * n[1] - self.x

    def describe(self) -> str:
        """'the wall plane at x=1.5 m' (azimuth 0) or '… 1.5 m from the origin at azimuth 30°'."""
        if self.azimuth_deg == 0.0:
            return f"the wall plane at x={self.x:g} m"
        return f"the wall plane {self.x:g} m from the origin at azimuth {self.azimuth_deg:g}°"

    def reason(self, time: float, position: ArrayLike) -> str:
        """The outcome text for a vehicle at NED ``position`` (3,) at ``time`` [s]."""
        past = float(self.past(position))
        where = (f"x={self.x + past:.3f} m" if self.azimuth_deg == 0.0
                 else f"{self.x + past:.3f} m along its normal")
        return f"{HIT_WIND_WALL} at t={time:.3f} s ({where}, {past:.3f} m past {self.describe()})"


@dataclass(frozen=True)
class SafetyLimits:
    """Bounds whose violation ends a run: ground plane, tilt from vertical, body rates, flight
    volume, and the wind wall when there is one (None: no fan-array wind generator)."""

    ground_z: float = 5.0  # NED z of the ground [m] (positive: below the origin)
    max_tilt_from_vertical: float = np.radians(85.0)  # [rad]
    max_body_rate: float = 30.0  # [rad/s]
    max_distance: float = 100.0  # [m] from the origin
    wall: WindWall | None = None


@dataclass(frozen=True)
class RunStop:
    """Why a run must end now: the :class:`Outcome` and its reason in words."""

    outcome: Outcome
    reason: str


@dataclass(frozen=True)
class CommandCheck:
    """Outcome of :meth:`PlantSimulator.sanitize_command`."""

    command: Array | None  # the command to apply, or None when rejected
    clamped: int  # how many channels were clamped into range
    reason: str | None  # why it was rejected or clamped (None when clean)


@dataclass(frozen=True)
class GroundTruth:
    """True state at one instant (NED / body FRD, SI units)."""

    position: Array  # (..., 3) NED [m]
    quaternion: Array  # (..., 4) body FRD → NED, (x, y, z, w)
    velocity_ned: Array  # (..., 3) [m/s]
    velocity_body: Array  # (..., 3) [m/s]
    body_rates: Array  # (..., 3) [rad/s]
    longitudinal: Array  # (..., 6) (x, z, u, w, θ, q)


class PlantSimulator:
    """A plant model with state, stepped in control periods of ``control_period`` [s]."""

    def __init__(
        self,
        params: VehicleParameters,
        model: str = "3dof",
        control_period: float = 0.005,
        physics_substeps: int = 5,
        limits: SafetyLimits | None = None,
        nominal_params: VehicleParameters | None = None,
    ) -> None:
        if model not in MODELS:
            raise ValueError(f"model '{model}' is not one of {sorted(MODELS)}")
        if not control_period > 0.0 or physics_substeps < 1:
            raise ValueError(
                f"control period {control_period} s and substeps {physics_substeps} must be > 0"
            )
        self.params = params
        self.model_name = model
        self.model = MODELS[model](params)
        self.nominal = NominalLongitudinalModel(nominal_params or params)
        self.control_period = control_period
        self.physics_substeps = physics_substeps
        self.limits = limits or SafetyLimits()
        self.state: Array = np.zeros(self.model.size)
        self.time = 0.0

    # -- state -----------------------------------------------------------------------------
    def reset(self, longitudinal: ArrayLike, actuators: ArrayLike) -> None:
        """Start from rigid state (x, z, u, w, θ, q) (batch allowed) and actuator states."""
        self.state = self.model.make_state(np.asarray(longitudinal, float),
                                           np.asarray(actuators, float))
        self.time = 0.0

    def set_state(self, state: ArrayLike) -> None:
        """Replace the full model state (e.g. a 6-DOF state with lateral motion)."""
        state = np.array(state, dtype=float)
        if state.shape[-1] != self.model.size:
            raise ValueError(f"{self.model_name} state needs {self.model.size} entries, "
                             f"got {state.shape[-1]}")
        self.state = self.model.normalize(state)

    # -- inputs ----------------------------------------------------------------------------
    def sanitize_command(self, command: ArrayLike) -> CommandCheck:
        """Validate an actuator command [δ_L, δ_R, σ_L, σ_R] (one run).

        Non-finite or wrongly sized → rejected (never integrated). Deflections beyond
        ±δ_max and throttles outside [0, 1] → clamped, and the count reported.
        """
        values = np.asarray(command, dtype=float)
        if values.shape != (L.COMMAND_SIZE,):
            return CommandCheck(None, 0, f"command has {values.size} values, expected 4 "
                                         f"({', '.join(L.JOINT_NAMES)})")
        floats = values.tolist()
        bad = [name for name, value in zip(L.JOINT_NAMES, floats, strict=True)
               if not math.isfinite(value)]
        if bad:
            return CommandCheck(None, 0, f"non-finite command on {', '.join(bad)}")
        limit = self.params.servo_max_deflection
        left_servo, right_servo, left_motor, right_motor = floats
        clipped = [min(max(left_servo, -limit), limit), min(max(right_servo, -limit), limit),
                   min(max(left_motor, 0.0), 1.0), min(max(right_motor, 0.0), 1.0)]
        changed = [i for i in range(L.COMMAND_SIZE) if clipped[i] != floats[i]]
        if changed:
            names = ", ".join(f"{L.JOINT_NAMES[i]}={floats[i]:.4g}" for i in changed)
            return CommandCheck(np.array(clipped), len(changed), f"clamped out-of-range {names}")
        return CommandCheck(np.array(clipped), 0, None)

    # -- dynamics --------------------------------------------------------------------------
    def step(self, command: ArrayLike, wind: ArrayLike, lumped: ArrayLike,
             rate: Array | None = None) -> None:
        """Integrate one control period with the inputs held (zero-order hold).

        ``rate``: :meth:`derivative` of the current state for these inputs, when the caller
        already has it (it is RK4's first stage)."""
        self.state = rk4_step(
            self.model, self.state, np.asarray(command, float), np.asarray(wind, float),
            np.asarray(lumped, float), self.control_period, self.physics_substeps, rate,
        )
        self.time += self.control_period

    def derivative(self, command: ArrayLike, wind: ArrayLike, lumped: ArrayLike) -> Array:
        """ẋ of the current state."""
        return self.model.derivative(self.state, np.asarray(command, float),
                                     np.asarray(wind, float), np.asarray(lumped, float))

    def actual_accelerations(self, command: ArrayLike, wind: ArrayLike,
                             lumped: ArrayLike, rate: Array | None = None) -> Array:
        """(u̇, ẇ, q̇) of the true plant now: NED accelerations and body pitch acceleration
        (``rate``: :meth:`derivative` for these inputs, when the caller already has it)."""
        if rate is None:
            rate = self.derivative(command, wind, lumped)
        if self.model_name == "3dof":
            return rate[..., [L.LON_U, L.LON_W, L.LON_PITCH_RATE]]
        return rate[..., [3, 5, 11]]

    def true_disturbance(self, command: ArrayLike, wind: ArrayLike, lumped: ArrayLike,
                         rate: Array | None = None) -> Array:
        """d = (d_u, d_w, d_q): actual minus nominal-model acceleration (docs/design.md §5).

        The nominal model sees the commanded inputs (common δ = mean servo command, common
        σ_T = mean throttle), still air and no disturbance; so d collects wind, the injected
        lumped disturbance, actuator lag, asymmetry and any plant/model mismatch. ``rate``:
        :meth:`derivative` for these inputs, when the caller already has it
        (:func:`stvtol_dynamics.kernels.true_disturbance_rows`).
        """
        if rate is None:
            rate = self.derivative(command, wind, lumped)
        lead, (states, rates, commands) = as_rows(
            (self.state, self.model.size), (rate, self.model.size), (command, L.COMMAND_SIZE))
        out = np.empty((states.shape[0], L.DISTURBANCE_SIZE))
        K.true_disturbance_rows(self.model.kind, self.nominal.constants, states, rates,
                                commands, out)
        return from_rows(lead, out)

    # -- outputs ---------------------------------------------------------------------------
    def ground_truth(self) -> GroundTruth:
        """Position, attitude, velocities and rates of the current state
        (:func:`stvtol_dynamics.kernels.ground_truth_rows`)."""
        lead, (states,) = as_rows((self.state, self.model.size))
        fields = [np.empty((states.shape[0], size)) for size in (3, 4, 3, 3, 3, 6)]
        K.ground_truth_rows(self.model.kind, states, *fields)
        return GroundTruth(*(from_rows(lead, field) for field in fields))

    def specific_force(self, command: ArrayLike, wind: ArrayLike, lumped: ArrayLike,
                       truth: GroundTruth | None = None) -> Array:
        """Accelerometer truth R(q)ᵀ(v̇ − g e_z) in body FRD [m/s²] (``truth``: the current
        :meth:`ground_truth`, when the caller already has it;
        :func:`stvtol_dynamics.kernels.specific_force_rows`)."""
        rate = self.derivative(command, wind, lumped)
        truth = truth or self.ground_truth()
        lead, (rates, quaternions) = as_rows((rate, self.model.size), (truth.quaternion, 4))
        out = np.empty((rates.shape[0], 3))
        K.specific_force_rows(self.model.kind, self.model.constants.gravity, rates, quaternions,
                              out)
        return from_rows(lead, out)

    def divergence(self, truth: GroundTruth | None = None) -> str | None:
        """Why the run must stop (non-finite state, ground impact, the wind wall, leaving the
        flight volume, runaway), or None (``truth``: the current :meth:`ground_truth`, when
        the caller already has it). :meth:`check` adds the :class:`Outcome`."""
        stop = self.check(truth)
        return None if stop is None else stop.reason

    def check(self, truth: GroundTruth | None = None) -> RunStop | None:
        """The outcome and reason that end the run now (over a batch: the first check in
        :mod:`stvtol_dynamics.kernels.checks` order that any row fails, with the worst value
        over the rows failing it), or None while it may go on."""
        codes, values, positions = self._row_checks(truth)
        failing = codes[codes > K.checks.NONE]
        if failing.size == 0:
            return None
        code = int(failing.min())
        rows = np.flatnonzero(codes == code)
        worst = int(rows[np.argmax(values[rows])])
        return self._stop(code, float(values[worst]), positions[worst])

    def row_stops(self, truth: GroundTruth | None = None) -> list[RunStop | None]:
        """:meth:`check` for every row separately (same rules, same order, same texts): the
        stop of each row, None for rows that go on (one entry for a single run)."""
        codes, values, positions = self._row_checks(truth)
        return [None if code == K.checks.NONE else self._stop(int(code), float(value), position)
                for code, value, position in zip(codes, values, positions, strict=True)]

    def _row_checks(self, truth: GroundTruth | None) -> tuple[Array, Array, Array]:
        """(codes, values, positions (B, 3)) of :func:`stvtol_dynamics.kernels.run_check_rows`."""
        truth = truth or self.ground_truth()
        _, (states, positions, quaternions, rates) = as_rows(
            (self.state, self.model.size), (truth.position, 3), (truth.quaternion, 4),
            (truth.body_rates, 3))
        limits, wall = self.limits, self.limits.wall
        north, east, _ = wall.normal if wall is not None else (0.0, 0.0, 0.0)
        codes = np.empty(states.shape[0], dtype=np.int64)
        values = np.empty(states.shape[0])
        K.run_check_rows(states, positions, quaternions, rates, float(limits.ground_z),
                         wall is not None, float(north), float(east),
                         float(wall.x) if wall is not None else 0.0,
                         float(limits.max_distance), float(limits.max_tilt_from_vertical),
                         float(limits.max_body_rate), codes, values)
        return codes, values, positions

    def _stop(self, code: int, value: float, position: Array) -> RunStop:
        return self.stop_of(code, value, position, self.time)

    def stop_of(self, code: int, value: float, position: Array, time: float) -> RunStop:
        """The :class:`RunStop` of a failed check ``code`` with its ``value`` (see
        :mod:`stvtol_dynamics.kernels.checks`) for a row at NED ``position`` at ``time`` [s]
        (the texts of :meth:`check`)."""
        limits, t = self.limits, time
        checks = K.checks
        if code == checks.NON_FINITE:
            return RunStop(Outcome.DIVERGED, f"state became non-finite at t={t:.3f} s")
        if code == checks.GROUND:
            return RunStop(Outcome.DIVERGED, f"ground impact at t={t:.3f} s (z={value:.2f} m "
                           f"≥ ground {limits.ground_z} m)")
        if code == checks.WIND_WALL and limits.wall is not None:
            return RunStop(Outcome.HIT_WIND_WALL, limits.wall.reason(t, position))
        if code == checks.VOLUME:
            return RunStop(Outcome.DIVERGED, f"vehicle left the {limits.max_distance} m flight "
                           f"volume at t={t:.3f} s")
        if code == checks.TILT:
            return RunStop(Outcome.DIVERGED,
                           f"attitude runaway at t={t:.3f} s: nose {math.degrees(value):.1f}° "
                           f"from vertical > {np.degrees(limits.max_tilt_from_vertical):.0f}°")
        return RunStop(Outcome.DIVERGED, f"attitude runaway at t={t:.3f} s: body rate "
                       f"{value:.1f} rad/s > {limits.max_body_rate}")
