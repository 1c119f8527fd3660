"""Hover trim (docs/design.md §5): inputs and pitch that hold a position in a constant wind.

Solves the nominal 3-DOF equations u̇ = ẇ = q̇ = 0 at zero velocity and pitch rate for the
pitch θ, the common deflection δ and the common throttle σ_T with
``scipy.optimize.least_squares`` (bounded: θ ∈ [0, π], |δ| ≤ δ_max, σ_T ∈ [0, 1]).
:func:`hover_trim` continues one branch from still air (the trim the vehicle reaches as the
wind builds up); :func:`hover_trims` returns every trim it finds from a grid of starts over the
whole box (other branches, folds), and :func:`trim_jacobian` the 3×3 Jacobian
∂(u̇, ẇ, q̇)/∂(θ, δ, σ_T) whose singularity marks a fold. The motor and servo states of a
trimmed vehicle equal their commands, so the actuator state [T_L, T_R, δ_L, δ_R] =
[σ_T T_max, σ_T T_max, δ, δ].
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from stvtol_dynamics.kernels import longitudinal_accelerations, vehicle_constants
from stvtol_dynamics.parameters import VehicleParameters

#: Largest wind-speed increment [m/s] between two solves of the continuation.
CONTINUATION_STEP = 0.25
#: A trim whose acceleration residual exceeds this [m/s², rad/s²] is reported as a failure.
TRIM_TOLERANCE = 1e-8
#: Multi-start grid of :func:`hover_trims`: θ [rad] over (0, π), δ as fractions of ±δ_max,
#: σ_T [0..1].
START_PITCHES = tuple(np.linspace(0.1, np.pi - 0.1, 9).tolist())
START_DEFLECTION_FRACTIONS = (-0.6, 0.0, 0.6)
START_THROTTLES = (0.3, 0.7)
#: Two converged solutions closer than this in (θ [rad], δ [rad], σ_T) (∞-norm) are one trim.
DUPLICATE_DISTANCE = 1e-5

#: Scouting stage of :func:`equilibria`: residual evaluations per start, the residual
#: [m/s², rad/s²] below which a scout is polished, and the distance under which two scouts are
#: taken for one.
SCOUT_EVALUATIONS = 60
SCOUT_RESIDUAL = 1e-3
SCOUT_DISTANCE = 1e-3

Residual = Callable[[NDArray[np.float64]], NDArray[np.float64]]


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


def trim_residual(params: VehicleParameters, unknowns: Sequence[float],
                  wind_ned: Sequence[float] = (0.0, 0.0, 0.0)) -> NDArray[np.float64]:
    """(u̇, ẇ, q̇) [m/s², m/s², rad/s²] of the nominal 3-DOF equations at zero velocity and
    pitch rate for ``unknowns`` = (θ [rad], δ [rad], σ_T) in the NED wind [m/s]: zero at a trim
    (the kernel :func:`stvtol_dynamics.kernels.longitudinal_accelerations`, both units
    alike)."""
    pitch, deflection, throttle = (float(v) for v in unknowns)
    thrust = throttle * params.max_thrust_per_unit
    return np.array(longitudinal_accelerations(
        vehicle_constants(params), 0.0, 0.0, pitch, 0.0, thrust, thrust, deflection,
        deflection, float(wind_ned[0]), float(wind_ned[2])), dtype=float)


def trim_bounds(params: VehicleParameters) -> tuple[list[float], list[float]]:
    """Box of the trim unknowns: θ ∈ [0, π], |δ| ≤ δ_max, σ_T ∈ [0, 1]."""
    limit = params.servo_max_deflection
    return [0.0, -limit, 0.0], [np.pi, limit, 1.0]


def equilibria(residual: Residual, bounds: tuple[Sequence[float], Sequence[float]],
               starts: Sequence[Sequence[float]], tolerance: float = TRIM_TOLERANCE,
               duplicate_distance: float = DUPLICATE_DISTANCE) -> list[NDArray[np.float64]]:
    """Every zero of ``residual`` inside ``bounds`` reached from ``starts``.

    Two stages of bounded ``least_squares``: every start gets a short solve (tolerances 1e-8,
    at most ``SCOUT_EVALUATIONS`` residual evaluations); the candidates that got below
    ``SCOUT_RESIDUAL`` and are not within ``SCOUT_DISTANCE`` of an earlier one are polished
    (tolerances 1e-15). A polished solution counts when max|residual| ≤ ``tolerance``;
    solutions within ``duplicate_distance`` (∞-norm) of one already found are dropped.
    Sorted by the first unknown."""
    lower, upper = np.asarray(bounds[0], float), np.asarray(bounds[1], float)
    candidates: list[NDArray[np.float64]] = []
    for start in starts:
        x0 = np.clip(np.asarray(start, float), lower, upper)
        scout = least_squares(residual, x0, bounds=(lower, upper), xtol=1e-8, ftol=1e-8,
                              gtol=1e-8, max_nfev=SCOUT_EVALUATIONS)
        if not float(np.max(np.abs(scout.fun))) <= SCOUT_RESIDUAL:
            continue
        if any(float(np.max(np.abs(scout.x - other))) < SCOUT_DISTANCE for other in candidates):
            continue
        candidates.append(np.asarray(scout.x, float))
    found: list[NDArray[np.float64]] = []
    for x0 in candidates:
        solution = least_squares(residual, x0, bounds=(lower, upper), xtol=1e-15, ftol=1e-15,
                                 gtol=1e-15)
        if not float(np.max(np.abs(solution.fun))) <= tolerance:
            continue
        if any(float(np.max(np.abs(solution.x - other))) < duplicate_distance
               for other in found):
            continue
        found.append(np.asarray(solution.x, float))
    return sorted(found, key=lambda x: float(x[0]))


def trim_starts(params: VehicleParameters) -> list[tuple[float, float, float]]:
    """The multi-start grid of :func:`hover_trims` (see ``START_*``)."""
    limit = params.servo_max_deflection
    return [(pitch, fraction * limit, throttle) for pitch in START_PITCHES
            for fraction in START_DEFLECTION_FRACTIONS for throttle in START_THROTTLES]


def hover_trims(params: VehicleParameters,
                wind_ned: tuple[float, float, float] = (0.0, 0.0, 0.0),
                starts: Sequence[Sequence[float]] | None = None) -> list[HoverTrim]:
    """Every hover trim (zero velocity) in a constant NED wind [m/s] within the actuator limits.

    Multi-start :func:`equilibria` over θ ∈ [0, π] × δ × σ_T (``starts``, default
    :func:`trim_starts`: 9 × 3 × 2 points) plus the continuation trim of :func:`hover_trim`
    (when it exists) as one more start; converged solutions (max residual ≤
    ``TRIM_TOLERANCE``) deduplicated and sorted by pitch. An empty list: no trim found."""
    wind = (float(wind_ned[0]), float(wind_ned[1]), float(wind_ned[2]))
    grid = list(trim_starts(params) if starts is None else starts)
    try:
        branch = hover_trim(params, wind)
        grid.insert(0, (branch.pitch, branch.deflection, branch.throttle))
    except TrimError:
        pass

    def residual(unknowns: NDArray[np.float64]) -> NDArray[np.float64]:
        return trim_residual(params, unknowns, wind)

    trims = []
    for x in equilibria(residual, trim_bounds(params), grid):
        error = float(np.max(np.abs(residual(x))))
        trims.append(HoverTrim(float(x[0]), float(x[1]), float(x[2]), wind, error))
    return trims


def trim_jacobian(params: VehicleParameters, trim: HoverTrim,
                  step: float = 1e-6) -> NDArray[np.float64]:
    """J = ∂(u̇, ẇ, q̇)/∂(θ, δ, σ_T) at a trim, 3×3, by central differences of
    :func:`trim_residual` (step [rad, rad, 1]); det J = 0 at a fold of the trim curve."""
    x0 = np.array([trim.pitch, trim.deflection, trim.throttle])
    columns = []
    for i in range(3):
        e = np.zeros(3)
        e[i] = step
        columns.append((trim_residual(params, x0 + e, trim.wind_ned)
                        - trim_residual(params, x0 - e, trim.wind_ned)) / (2.0 * step))
    return np.column_stack(columns)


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
        return trim_residual(params, unknowns, (wind_x, 0.0, wind_z))

    bounds = trim_bounds(params)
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
