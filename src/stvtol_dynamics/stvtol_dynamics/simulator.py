"""The plant core: one (or a batch of) simulated ST-VTOL(s) stepped at the control rate.

Owns the model state, applies a validated actuator command with zero-order hold over the
control period (RK4 substeps at the physics rate, DESIGN.md §4), computes the true lumped
disturbance d = (actual acceleration) − (nominal-model acceleration with the commanded inputs)
(DESIGN.md §5), the ground-truth outputs and the divergence checks. No ROS in here: the
``plant`` node, the batch simulator and the tests all drive this class.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_dynamics import layout as L
from stvtol_dynamics.integrator import rk4_step
from stvtol_dynamics.longitudinal import LongitudinalModel
from stvtol_dynamics.nominal import NominalLongitudinalModel
from stvtol_dynamics.parameters import VehicleParameters
from stvtol_dynamics.six_dof import SixDofModel, rotation_matrices

Array = NDArray[np.float64]

MODELS = {"3dof": LongitudinalModel, "6dof": SixDofModel}


@dataclass(frozen=True)
class SafetyLimits:
    """Bounds whose violation ends a run: ground plane, tilt from vertical, body rates."""

    ground_z: float = 5.0  # NED z of the ground [m] (positive: below the origin)
    max_tilt_from_vertical: float = np.radians(85.0)  # [rad]
    max_body_rate: float = 30.0  # [rad/s]
    max_distance: float = 100.0  # [m] from the origin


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
        if not np.all(np.isfinite(values)):
            bad = [L.JOINT_NAMES[i] for i in np.flatnonzero(~np.isfinite(values))]
            return CommandCheck(None, 0, f"non-finite command on {', '.join(bad)}")
        limit = self.params.servo_max_deflection
        clipped = values.copy()
        clipped[:2] = np.clip(values[:2], -limit, limit)
        clipped[2:] = np.clip(values[2:], 0.0, 1.0)
        changed = np.flatnonzero(clipped != values)
        if changed.size:
            names = ", ".join(f"{L.JOINT_NAMES[i]}={values[i]:.4g}" for i in changed)
            return CommandCheck(clipped, int(changed.size), f"clamped out-of-range {names}")
        return CommandCheck(clipped, 0, None)

    # -- dynamics --------------------------------------------------------------------------
    def step(self, command: ArrayLike, wind: ArrayLike, lumped: ArrayLike) -> None:
        """Integrate one control period with the inputs held (zero-order hold)."""
        self.state = rk4_step(
            self.model, self.state, np.asarray(command, float), np.asarray(wind, float),
            np.asarray(lumped, float), self.control_period, self.physics_substeps,
        )
        self.time += self.control_period

    def derivative(self, command: ArrayLike, wind: ArrayLike, lumped: ArrayLike) -> Array:
        """ẋ of the current state."""
        return self.model.derivative(self.state, np.asarray(command, float),
                                     np.asarray(wind, float), np.asarray(lumped, float))

    def actual_accelerations(self, command: ArrayLike, wind: ArrayLike,
                             lumped: ArrayLike) -> Array:
        """(u̇, ẇ, q̇) of the true plant now: NED accelerations and body pitch acceleration."""
        rate = self.derivative(command, wind, lumped)
        if self.model_name == "3dof":
            return rate[..., [L.LON_U, L.LON_W, L.LON_PITCH_RATE]]
        return rate[..., [3, 5, 11]]

    def true_disturbance(self, command: ArrayLike, wind: ArrayLike, lumped: ArrayLike) -> Array:
        """d = (d_u, d_w, d_q): actual minus nominal-model acceleration (DESIGN.md §5).

        The nominal model sees the commanded inputs (common δ = mean servo command, common
        σ_T = mean throttle), still air and no disturbance; so d collects wind, the injected
        lumped disturbance, actuator lag, asymmetry and any plant/model mismatch.
        """
        command = np.asarray(command, float)
        actual = self.actual_accelerations(command, wind, lumped)
        inputs = np.stack([0.5 * (command[..., L.LEFT_SERVO] + command[..., L.RIGHT_SERVO]),
                           0.5 * (command[..., L.LEFT_MOTOR] + command[..., L.RIGHT_MOTOR])],
                          axis=-1)
        nominal = self.nominal.accelerations(self.model.longitudinal_state(self.state), inputs)
        return actual - nominal

    # -- outputs ---------------------------------------------------------------------------
    def ground_truth(self) -> GroundTruth:
        """Position, attitude, velocities and rates of the current state."""
        longitudinal = self.model.longitudinal_state(self.state)
        if self.model_name == "3dof":
            s = self.state
            half = 0.5 * s[..., L.LON_PITCH]
            zeros = np.zeros_like(half)
            quaternion = np.stack([zeros, np.sin(half), zeros, np.cos(half)], axis=-1)
            position = np.stack([s[..., L.LON_X], zeros, s[..., L.LON_Z]], axis=-1)
            velocity = np.stack([s[..., L.LON_U], zeros, s[..., L.LON_W]], axis=-1)
            rates = np.stack([zeros, s[..., L.LON_PITCH_RATE], zeros], axis=-1)
        else:
            s = self.state
            quaternion = s[..., L.SIX_QUATERNION].copy()
            position = s[..., L.SIX_POSITION].copy()
            velocity = s[..., L.SIX_VELOCITY].copy()
            rates = s[..., L.SIX_RATES].copy()
        rotation = rotation_matrices(quaternion)
        velocity_body = np.einsum("...ji,...j->...i", rotation, velocity)
        return GroundTruth(position, quaternion, velocity, velocity_body, rates, longitudinal)

    def specific_force(self, command: ArrayLike, wind: ArrayLike, lumped: ArrayLike,
                       truth: GroundTruth | None = None) -> Array:
        """Accelerometer truth R(q)ᵀ(v̇ − g e_z) in body FRD [m/s²] (``truth``: the current
        :meth:`ground_truth`, when the caller already has it)."""
        rate = self.derivative(command, wind, lumped)
        if self.model_name == "3dof":
            zeros = np.zeros_like(rate[..., L.LON_U])
            acceleration = np.stack([rate[..., L.LON_U], zeros, rate[..., L.LON_W]], axis=-1)
        else:
            acceleration = rate[..., L.SIX_VELOCITY]
        acceleration = acceleration - np.array([0.0, 0.0, self.params.gravity])
        truth = truth or self.ground_truth()
        return np.einsum("...ji,...j->...i", rotation_matrices(truth.quaternion), acceleration)

    def divergence(self, truth: GroundTruth | None = None) -> str | None:
        """Why the run must stop (non-finite state, ground impact, runaway), or None
        (``truth``: the current :meth:`ground_truth`, when the caller already has it)."""
        if not np.all(np.isfinite(self.state)):
            return f"state became non-finite at t={self.time:.3f} s"
        truth = truth or self.ground_truth()
        limits = self.limits
        if np.any(truth.position[..., 2] >= limits.ground_z):
            return (f"ground impact at t={self.time:.3f} s (z={np.max(truth.position[..., 2]):.2f}"
                    f" m ≥ ground {limits.ground_z} m)")
        if np.any(np.linalg.norm(truth.position, axis=-1) > limits.max_distance):
            return f"vehicle left the {limits.max_distance} m flight volume at t={self.time:.3f} s"
        x, y, z, w = (truth.quaternion[..., i] for i in range(4))
        nose_up = -2.0 * (x * z - w * y)  # −(R e_x)_z: the nose's upward NED component
        tilt = np.arccos(np.clip(nose_up, -1.0, 1.0))
        if np.any(tilt > limits.max_tilt_from_vertical):
            return (f"attitude runaway at t={self.time:.3f} s: nose {np.degrees(tilt.max()):.1f}° "
                    f"from vertical > {np.degrees(limits.max_tilt_from_vertical):.0f}°")
        if np.any(np.abs(truth.body_rates) > limits.max_body_rate):
            return (f"attitude runaway at t={self.time:.3f} s: body rate "
                    f"{np.abs(truth.body_rates).max():.1f} rad/s > {limits.max_body_rate}")
        return None
