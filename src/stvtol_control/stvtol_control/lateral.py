"""Roll and yaw hold for the 6-DOF plant (DESIGN.md §8 "Lateral").

Attitude split: R = R_y(θ)·R_res with θ the longitudinal pitch (:func:`quaternion_to_pitch`);
the residual rotation vector of R_res has body-x (roll φ, about the nose axis) and body-z (yaw ψ)
components. Roll comes from opposite deflections (δ_roll), yaw from differential thrust
(Δσ_yaw); the PD+I laws act through the nominal input gains at hover

    b_roll = 2 l_y T₀ / I_xx   (∂ṗ/∂δ_roll),   b_yaw = 2 l_y T_max / I_zz  (∂ṙ/∂Δσ_yaw),
    δ_roll = −(ω² φ + 2ζω p + k_i ∫φ)/b_roll,  Δσ_yaw = −(ω² ψ + 2ζω r + k_i ∫ψ)/b_yaw .
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from stvtol_common.frames import pitch_to_quaternion, quaternion_to_pitch

Array = NDArray[np.float64]


def roll_yaw_errors(quaternion_xyzw: ArrayLike) -> Array:
    """(φ, ψ) [rad], shape (..., 2): body-x and body-z parts of R_y(θ)ᵀ R."""
    q = np.asarray(quaternion_xyzw, dtype=float)
    flat = q.reshape(-1, 4)
    pitch_only = Rotation.from_quat(pitch_to_quaternion(quaternion_to_pitch(flat)))
    residual = (pitch_only.inv() * Rotation.from_quat(flat)).as_rotvec()
    return residual[:, [0, 2]].reshape(q.shape[:-1] + (2,))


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


def hover_lateral_input_gains(params: object, throttle: float,
                              deflection: float = 0.0) -> tuple[float, float]:
    """(b_roll, b_yaw) of the vehicle at a hover trim (see module docstring)."""
    arm = params.propeller_lateral_arm
    thrust = throttle * params.max_thrust_per_unit
    b_roll = 2.0 * arm * thrust * np.cos(deflection) / params.inertia_xx
    b_yaw = 2.0 * arm * params.max_thrust_per_unit * np.cos(deflection) / params.inertia_zz
    return float(b_roll), float(b_yaw)


class LateralPID:
    """Batch roll/yaw hold to zero: (φ, ψ, p, r) → (δ_roll, Δσ_yaw)."""

    def __init__(self, gains: LateralGains, input_gains: tuple[float, float],
                 batch_shape: tuple[int, ...] = ()) -> None:
        self.gains = gains
        self.input_gains = np.array([
            gains.roll_input_gain if gains.roll_input_gain is not None else input_gains[0],
            gains.yaw_input_gain if gains.yaw_input_gain is not None else input_gains[1]])
        self.integral: Array = np.zeros(batch_shape + (2,))

    def control(self, angles: ArrayLike, rates: ArrayLike, dt: float,
                integrate: bool = True) -> Array:
        """(δ_roll, Δσ_yaw) before the allocation's headroom limits."""
        g = self.gains
        angles = np.asarray(angles, float)
        if integrate:
            self.integral = self.integral + angles * dt
        demand = (g.omega**2 * angles + 2.0 * g.damping * g.omega * np.asarray(rates, float)
                  + g.ki * self.integral)
        return -demand / self.input_gains
