"""Roll and yaw hold for the 6-DOF plant (docs/design.md §8 "Lateral").

Attitude split: R = R_y(θ)·R_res with θ the longitudinal pitch (:func:`quaternion_to_pitch`);
the residual rotation vector of R_res has body-x (roll φ, about the nose axis) and body-z (yaw ψ)
components. Roll comes from opposite deflections (δ_roll), yaw from differential thrust
(Δσ_yaw); the PD+I laws act through the plant's input gains at the hover trim,
b_roll = ∂ṗ/∂δ_roll and b_yaw = ∂ṙ/∂Δσ_yaw (:func:`hover_lateral_input_gains`),

    δ_roll = −(ω² e_φ + 2ζω p + k_i ∫e_φ)/b_roll,  Δσ_yaw = −(ω² e_ψ + 2ζω r + k_i ∫e_ψ)/b_yaw

with e = (φ − φ_r, ψ − ψ_r). docs/design.md §8 holds both at zero (φ_r = ψ_r = 0). At hover the nose
(body x) is vertical, so φ turns the belly (the heading the wind meets) and ψ tilts the thrust
axis sideways: a rotation ψ about body z moves the nose toward +y (nose_y = sin ψ).

**Lateral position loop (extension; docs/design.md §8 is silent on y).** Holding ψ = 0 leaves the
vehicle nothing to push against a side force, so in a crosswind it drifts downwind without
bound. :class:`LateralPositionLoop` mirrors the horizontal x loop (same gains, same
anti-windup): ψ_r = sat((k_y e_y + k_v e_v + k_i ∫e_y)/g, tilt_limit) with e_y = y_d − y,
e_v = −v_y [m, m/s], then the pitch command's prefilter (ω = 15 rad/s) gives (ψ_r, ψ̇_r)
for the hold (the controller does that). It is on by default in the 6-DOF controller and can
be switched off (``lateral_position_loop: false``), which gives the docs/design.md's literal "hold
zero".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from stvtol_common.frames import pitch_to_quaternion
from stvtol_control.kernels.attitude import roll_yaw_rows
from stvtol_control.kernels.lateral import LateralConstants, lateral_rows
from stvtol_control.position_loop import HorizontalPositionLoop, PositionLoopGains
from stvtol_control.rows import as_rows, own_state
from stvtol_dynamics import layout as L
from stvtol_dynamics.parameters import VehicleParameters
from stvtol_dynamics.six_dof import SixDofModel
from stvtol_dynamics.trim import HoverTrim

Array = NDArray[np.float64]


def check_quaternions(quaternions: Array) -> None:
    """Raise ValueError (as ``quaternion_to_pitch`` does) for a zero or NaN quaternion in the
    rows of ``quaternions`` (..., 4)."""
    if not (np.abs(quaternions).max(axis=-1) > 0.0).all():  # max |q_i| > 0, NaN fails
        raise ValueError(f"quaternion {np.asarray(quaternions).tolist()} has zero or NaN norm")


def roll_yaw_errors(quaternion_xyzw: ArrayLike) -> Array:
    """(φ, ψ) [rad], shape (..., 2): body-x and body-z parts of R_y(θ)ᵀ R
    (:func:`stvtol_control.kernels.attitude.roll_yaw_rows`)."""
    q = np.asarray(quaternion_xyzw, dtype=float)
    rows = as_rows(q, q.shape[:-1], 4)
    check_quaternions(rows)
    out = np.empty(q.shape[:-1] + (2,))
    roll_yaw_rows(rows, out.reshape(-1, 2))
    return out


@dataclass(frozen=True)
class LateralGains:
    """Bandwidth ω [rad/s], damping ζ, integral gain k_i [1/s³], input gains b [1/s² per unit]
    (None: the vehicle's hover values, :func:`hover_lateral_input_gains`)."""

    omega: float = 8.0
    damping: float = 0.9
    ki: float = 10.0
    roll_input_gain: float | None = None
    yaw_input_gain: float | None = None

    def __post_init__(self) -> None:
        if not (self.omega > 0 and self.damping > 0 and self.ki >= 0):
            raise ValueError(f"lateral gains ω={self.omega}, ζ={self.damping}, k_i={self.ki} "
                             "must be positive (k_i ≥ 0)")
        for gain in (self.roll_input_gain, self.yaw_input_gain):
            if gain is not None and not gain > 0:
                raise ValueError(f"lateral input gain {gain} must be > 0")


#: Central-difference steps of the lateral input gains: δ_roll [rad], Δσ_yaw [throttle].
LATERAL_INPUT_STEPS = (1e-6, 1e-6)


def hover_lateral_input_gains(params: VehicleParameters, trim: HoverTrim) -> tuple[float, float]:
    """(b_roll, b_yaw) = (∂ṗ/∂δ_roll, ∂ṙ/∂Δσ_yaw) of the 6-DOF plant at a hover trim [1/s²].

    Central differences of :class:`stvtol_dynamics.six_dof.SixDofModel` with the actuator
    states moved as the allocation moves them (δ_L,R = δ ± δ_roll, T_L,R = T ± Δσ T_max), so
    every term the plant has — thrust arms, propeller torques and the propeller wash on the
    wing, which straightens a tilted jet and takes back part of its side force — is in the
    gain (closed forms such as 2 l_y T₀/I_xx miss the wash).
    """
    model = SixDofModel(params)
    state = model.make_state(trim.longitudinal_state(), trim.actuator_state(params))
    zeros = np.zeros(3)
    roll_step, yaw_step = LATERAL_INPUT_STEPS
    shifts = np.zeros((4, state.shape[-1]))
    thrust_l, thrust_r, deflection_l, deflection_r = (L.SIX_RIGID_SIZE + i for i in range(4))
    for row, sign in ((0, 1.0), (1, -1.0)):
        shifts[row, deflection_l], shifts[row, deflection_r] = sign * roll_step, -sign * roll_step
        step = sign * yaw_step * params.max_thrust_per_unit
        shifts[2 + row, thrust_l], shifts[2 + row, thrust_r] = step, -step
    rates = np.array([model.derivative(state + shift, trim.command(), zeros, zeros)
                      [L.SIX_RATES] for shift in shifts])
    b_roll = (rates[0, 0] - rates[1, 0]) / (2.0 * roll_step)
    b_yaw = (rates[2, 2] - rates[3, 2]) / (2.0 * yaw_step)
    return float(b_roll), float(b_yaw)


class LateralPID:
    """Batch roll/yaw hold to zero: (φ, ψ, p, r) → (δ_roll, Δσ_yaw)
    (:func:`stvtol_control.kernels.lateral.lateral_rows`)."""

    def __init__(self, gains: LateralGains, input_gains: tuple[float, float],
                 batch_shape: tuple[int, ...] = ()) -> None:
        self.gains = gains
        self.input_gains = np.array([
            gains.roll_input_gain if gains.roll_input_gain is not None else input_gains[0],
            gains.yaw_input_gain if gains.yaw_input_gain is not None else input_gains[1]])
        self.constants = LateralConstants(float(gains.omega), float(gains.damping),
                                          float(gains.ki), float(self.input_gains[0]),
                                          float(self.input_gains[1]))
        self.batch_shape = tuple(batch_shape)
        self.integral: Array = np.zeros(self.batch_shape + (2,))

    def control(self, angles: ArrayLike, rates: ArrayLike, dt: float,
                integrate: bool = True) -> Array:
        """(δ_roll, Δσ_yaw) [rad, throttle] before the allocation's headroom limits, for the
        attitude errors (e_φ, e_ψ) [rad] and body rates (p, r) [rad/s]."""
        shape = self.batch_shape
        self.integral = own_state(self.integral, shape + (2,))
        out = np.empty(shape + (2,))
        lateral_rows(self.constants, as_rows(angles, shape, 2), as_rows(rates, shape, 2),
                     float(dt), int(integrate), self.integral.reshape(-1, 2),
                     out.reshape(-1, 2))
        return out


def attitude_with_roll_yaw(pitch: ArrayLike, roll: ArrayLike, yaw: ArrayLike) -> Array:
    """Quaternion(s) (x, y, z, w) of R_y(θ)·Exp(φ e_x + ψ e_z) (θ, φ, ψ in rad); pure pitch
    when φ = ψ = 0. :func:`roll_yaw_errors` inverts it exactly when φ = 0 or ψ = 0 (the
    controller's reference has φ_r = 0); with both non-zero the nose tilts out of the pitch
    plane by (1 − cos|v|)φψ/|v|² and the split differs at second order."""
    pitch = np.asarray(pitch, float)
    roll, yaw = np.broadcast_arrays(np.asarray(roll, float), np.asarray(yaw, float))
    shape = np.broadcast_shapes(pitch.shape, roll.shape)
    rotvec = np.zeros(shape + (3,))
    rotvec[..., 0], rotvec[..., 2] = roll, yaw
    base = Rotation.from_quat(pitch_to_quaternion(np.broadcast_to(pitch, shape)).reshape(-1, 4))
    return (base * Rotation.from_rotvec(rotvec.reshape(-1, 3))).as_quat().reshape(shape + (4,))


@dataclass(frozen=True)
class LateralPositionGains:
    """y loop: k_y [1/s²], k_v [1/s], k_i [1/s³], sideways tilt limit [rad], g [m/s²];
    ``enabled`` False holds ψ_r = 0 (docs/design.md §8 literally). Defaults = the x loop's gains."""

    enabled: bool = True
    k_y: float = 1.0
    k_v: float = 1.6
    k_i: float = 0.25
    tilt_limit: float = np.radians(30.0)
    gravity: float = 9.81

    def as_position_gains(self) -> PositionLoopGains:
        """The same gains in the x loop's container (which validates them)."""
        return PositionLoopGains(self.k_y, self.k_v, self.k_i, self.tilt_limit, self.gravity)


class LateralPositionLoop:
    """Batch y loop: (y, v_y, y_d) → ψ_r [rad] (see the module docstring)."""

    def __init__(self, gains: LateralPositionGains, batch_shape: tuple[int, ...] = ()) -> None:
        self.gains = gains
        # The x loop with θ₀ = 0 returns −sat(·); ψ_r is +sat(·) (nose toward +y pushes +y).
        self.loop = HorizontalPositionLoop(gains.as_position_gains(), 0.0, batch_shape)

    @property
    def integral(self) -> Array:
        """∫e_y [m·s]."""
        return self.loop.integral

    def reset(self, integral: ArrayLike = 0.0) -> None:
        """Set ∫e_y [m·s]."""
        self.loop.reset(integral)

    def step(self, y: ArrayLike, v: ArrayLike, y_ref: ArrayLike, dt: float,
             integrate: bool = True) -> Array:
        """ψ_r [rad]; 0 when the loop is disabled."""
        y = np.asarray(y, float)
        if not self.gains.enabled:
            return np.zeros(np.broadcast_shapes(y.shape, self.loop.integral.shape))
        negative, _ = self.loop.step(y, v, y_ref, 0.0, dt, integrate)
        return -negative
