"""Hover trim (DESIGN.md §5): inputs and pitch that hold a position in a constant wind.

Solves the nominal 3-DOF equations u̇ = ẇ = q̇ = 0 at zero velocity and pitch rate for the
pitch θ, the common deflection δ and the common throttle σ_T with
``scipy.optimize.least_squares`` (bounded: θ ∈ [0, π], |δ| ≤ δ_max, σ_T ∈ [0, 1]),
continued from still air. The motor and servo states of a trimmed vehicle equal their
commands, so the actuator state [T_L, T_R, δ_L, δ_R] = [σ_T T_max, σ_T T_max, δ, δ].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from stvtol_dynamics.longitudinal import longitudinal_accelerations
from stvtol_dynamics.parameters import VehicleParameters

#: Largest wind-speed increment [m/s] between two solves of the continuation.
CONTINUATION_STEP = 0.25
#: A trim whose acceleration residual exceeds this [m/s², rad/s²] is reported as a failure.
TRIM_TOLERANCE = 1e-8


class TrimError(RuntimeError):
    """No trim exists within the actuator limits for the requested condition."""


@dataclass(frozen=True)
class HoverTrim:
    """A hover trim: pitch θ [rad], deflection δ [rad], throttle σ_T, thrust per unit [N]."""

    pitch: float
    deflection: float
    throttle: float
    wind_ned: tuple[float, float, float]
    residual: float

    def thrust_per_unit(self, params: VehicleParameters) -> float:
        """T_i = σ_T·T_max [N]."""
        return self.throttle * params.max_thrust_per_unit

    def command(self) -> NDArray[np.float64]:
        """Actuator command [δ_L, δ_R, σ_L, σ_R] that holds the trim."""
        return np.array([self.deflection, self.deflection, self.throttle, self.throttle])

    def actuator_state(self, params: VehicleParameters) -> NDArray[np.float64]:
        """Steady actuator state [T_L, T_R, δ_L, δ_R]."""
        thrust = self.thrust_per_unit(params)
        return np.array([thrust, thrust, self.deflection, self.deflection])

    def longitudinal_state(self, x: float = 0.0, z: float = 0.0) -> NDArray[np.float64]:
        """Rigid-body state (x, z, u, w, θ, q) of the hovering vehicle at (x, z)."""
        return np.array([x, z, 0.0, 0.0, self.pitch, 0.0])


def hover_trim(
    params: VehicleParameters, wind_ned: tuple[float, float, float] = (0.0, 0.0, 0.0)
) -> HoverTrim:
    """Trim for hovering (zero velocity) in a constant NED wind [m/s].

    Raises :class:`TrimError` when the residual stays above ``TRIM_TOLERANCE`` (the wind is
    too strong for the actuator limits, for instance).
    """
    wind_x, _, wind_z = (float(w) for w in wind_ned)

    def residual(
        unknowns: NDArray[np.float64], wind_x: float, wind_z: float
    ) -> NDArray[np.float64]:
        pitch, deflection, throttle = unknowns
        thrust = throttle * params.max_thrust_per_unit
        u_dot, w_dot, q_dot = longitudinal_accelerations(
            np.float64(0.0),
            np.float64(0.0),
            pitch,
            np.float64(0.0),
            thrust,
            thrust,
            deflection,
            deflection,
            np.float64(wind_x),
            np.float64(wind_z),
            params,
        )
        return np.array([u_dot, w_dot, q_dot])

    limit = params.servo_max_deflection
    bounds = ([0.0, -limit, 0.0], [np.pi, limit, 1.0])
    # Continuation: follow the trim branch from still air (upright hover) out to the requested
    # wind in steps of at most CONTINUATION_STEP m/s, each solve starting from the last one,
    # so the result is the trim the vehicle reaches as the wind builds up.
    wind_speed = float(np.hypot(wind_x, wind_z))
    steps = max(1, int(np.ceil(wind_speed / CONTINUATION_STEP)))
    unknowns = np.array([np.pi / 2, 0.0, min(params.hover_throttle, 1.0)])
    error = np.inf
    for fraction in np.linspace(0.0, 1.0, steps + 1):
        wind = (fraction * wind_x, fraction * wind_z)
        solution = least_squares(
            residual, unknowns, args=wind, bounds=bounds, xtol=1e-15, ftol=1e-15, gtol=1e-15
        )
        unknowns = solution.x
        error = float(np.max(np.abs(solution.fun)))
    pitch, deflection, throttle = unknowns
    if error > TRIM_TOLERANCE:
        raise TrimError(
            f"no hover trim in wind {tuple(wind_ned)} m/s within the actuator limits "
            f"(best residual {error:.3g} at θ={np.degrees(pitch):.1f}°, "
            f"δ={np.degrees(deflection):.1f}°, σ={throttle:.3f})"
        )
    return HoverTrim(
        float(pitch),
        float(deflection),
        float(throttle),
        (float(wind_ned[0]), float(wind_ned[1]), float(wind_ned[2])),
        error,
    )
