"""Physical Dryden wind (MIL-F-8785C low altitude), batch-ready (docs/design.md §6).

Per batch row: three independent shaping filters (u: first order; v, w: the standard
second-order form, or the first-order simplification when ``shaping = "first_order"``) driven
by the row's own generator, intensities and scale lengths from :mod:`stvtol_wind.mil8785c` at
the current altitude, advanced exactly (:mod:`stvtol_wind.shaping_filters`) by r = VΔt/L.

Frames. The turbulence components (u, v, w) are taken along the mean-wind axes: u along the
direction the mean wind blows towards, χ = ψ_from + π (ψ_from = meteorological "from"
azimuth, clockwise from north), v 90° to its right (horizontal), w down. In NED:

    wind = W_mean·(cos χ, sin χ, 0) + u·(cos χ, sin χ, 0) + v·(−sin χ, cos χ, 0) + w·(0, 0, 1)

With ψ_from = 0 (the default) the mean wind blows along −x (south), like the FAWG wall.

Airspeed. The turbulence is convected past the vehicle at V = max(‖v_vehicle − W_mean‖,
V_min): Taylor's frozen-turbulence speed; V_min (> 0) keeps the correlation time L/V finite
when hovering in calm air (the Dryden model is undefined at V = 0).

Draw order per row (fixed, so runs are reproducible): at construction the stationary initial
states of u, v, w (n_u + n_v + n_w normals), then per step the process noise of u, v, w.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_wind.checks import finite, non_negative, positive
from stvtol_wind.mil8785c import low_altitude_scales
from stvtol_wind.noise import RowNormals
from stvtol_wind.shaping_filters import FIRST_ORDER, SECOND_ORDER, NormalisedFilter
from stvtol_wind.small_linalg import matvec

DRYDEN = "dryden"
SHAPING_CHOICES = (DRYDEN, FIRST_ORDER)


@dataclass(frozen=True)
class DrydenWindParameters:
    """Physical Dryden settings; validated on creation (``ValueError`` names the key).

    wind_speed_20ft: W₂₀ [m/s] ≥ 0; shaping: "dryden" (u first order, v/w second order) or
    "first_order" (all first order); min_airspeed: V_min [m/s] > 0; mean_wind_speed [m/s] ≥ 0;
    mean_wind_from_direction ψ_from [rad] (0 = from north, blowing along −x);
    altitude_offset: height of the NED origin above ground [m] (altitude h = offset − z).
    """

    wind_speed_20ft: float = 5.0
    shaping: str = DRYDEN
    min_airspeed: float = 1.0
    mean_wind_speed: float = 0.0
    mean_wind_from_direction: float = 0.0
    altitude_offset: float = 0.0

    def __post_init__(self) -> None:
        non_negative("wind_speed_20ft", self.wind_speed_20ft)
        if self.shaping not in SHAPING_CHOICES:
            raise ValueError(f"shaping = {self.shaping!r} must be one of {list(SHAPING_CHOICES)}")
        positive("min_airspeed", self.min_airspeed)
        non_negative("mean_wind_speed", self.mean_wind_speed)
        finite("mean_wind_from_direction", self.mean_wind_from_direction)
        finite("altitude_offset", self.altitude_offset)

    @property
    def blow_direction(self) -> float:
        """χ = ψ_from + π [rad]: azimuth the mean wind blows towards."""
        return self.mean_wind_from_direction + np.pi

    def turbulence_axes(self) -> NDArray[np.float64]:
        """3×3 matrix whose columns are the u, v, w axes in NED."""
        chi = self.blow_direction
        return np.array(
            [[np.cos(chi), -np.sin(chi), 0.0], [np.sin(chi), np.cos(chi), 0.0], [0.0, 0.0, 1.0]]
        )

    def mean_wind_ned(self) -> NDArray[np.float64]:
        """Mean wind velocity in NED [m/s]."""
        chi = self.blow_direction
        return self.mean_wind_speed * np.array([np.cos(chi), np.sin(chi), 0.0])


class DrydenWind:
    """Batch of Dryden wind generators; ``seeds`` int or array (its shape = batch shape).

    ``altitude_m`` sets the initial σ (stationary start at that altitude), broadcastable to
    the batch shape.
    """

    def __init__(
        self, parameters: DrydenWindParameters, seeds: ArrayLike, altitude_m: ArrayLike = 10.0
    ) -> None:
        self.parameters = parameters
        self._noise = RowNormals(seeds)
        self.batch_shape = self._noise.batch_shape
        vw_order = SECOND_ORDER if parameters.shaping == DRYDEN else FIRST_ORDER
        self._filters = [NormalisedFilter(FIRST_ORDER), NormalisedFilter(vw_order),
                         NormalisedFilter(vw_order)]
        self._states: list[NDArray[np.float64]] = []
        for channel_filter in self._filters:
            factor = channel_filter.stationary_factor()
            xi = self._noise.draw(channel_filter.state_size)
            self._states.append(matvec(factor, xi))
        self._scales = low_altitude_scales(
            np.broadcast_to(np.asarray(altitude_m, dtype=float), self.batch_shape),
            parameters.wind_speed_20ft,
        )

    def set_parameters(self, parameters: DrydenWindParameters) -> None:
        """Change W₂₀, mean wind, V_min or offset at runtime (the shaping cannot change)."""
        if parameters.shaping != self.parameters.shaping:
            raise ValueError("shaping cannot change after construction")
        self.parameters = parameters

    @property
    def turbulence(self) -> NDArray[np.float64]:
        """Current (u, v, w) turbulence along the mean-wind axes [m/s], ``batch + (3,)``."""
        normalised = np.stack(
            [
                matvec(f.C, state)[..., 0]
                for state, f in zip(self._states, self._filters, strict=True)
            ],
            axis=-1,
        )
        return self._scales.sigmas * normalised

    @property
    def value(self) -> NDArray[np.float64]:
        """Current total wind in NED [m/s] (mean + rotated turbulence), ``batch + (3,)``."""
        axes = self.parameters.turbulence_axes()
        return self.parameters.mean_wind_ned() + matvec(axes, self.turbulence)

    def airspeed_for(self, vehicle_velocity_ned: ArrayLike) -> NDArray[np.float64]:
        """V = max(‖v_vehicle − W_mean‖, V_min) [m/s] for NED velocities ``batch + (3,)``."""
        relative = np.asarray(vehicle_velocity_ned, dtype=float) - self.parameters.mean_wind_ned()
        return np.maximum(np.linalg.norm(relative, axis=-1), self.parameters.min_airspeed)

    def step(self, dt: ArrayLike, altitude_m: ArrayLike, airspeed: ArrayLike) -> NDArray:
        """Advance by Δt [s] at altitude h [m] and airspeed V [m/s]; return the NED wind.

        h and V (floored to V_min) hold over the step; σ and L are evaluated at h.
        """
        dt_array = np.asarray(dt, dtype=float)
        if not np.all(np.isfinite(dt_array)) or np.any(dt_array < 0.0):
            raise ValueError(f"dt = {dt!r} s must be finite and >= 0")
        speed = np.asarray(airspeed, dtype=float)
        if not np.all(np.isfinite(speed)):
            raise ValueError(f"airspeed = {airspeed!r} m/s must be finite")
        speed = np.broadcast_to(np.maximum(speed, self.parameters.min_airspeed), self.batch_shape)
        self._scales = low_altitude_scales(
            np.broadcast_to(np.asarray(altitude_m, dtype=float), self.batch_shape),
            self.parameters.wind_speed_20ft,
        )
        lengths = self._scales.lengths
        distance = np.broadcast_to(dt_array, self.batch_shape) * speed
        for index, channel_filter in enumerate(self._filters):
            transition, noise_factor = channel_filter.discretise(distance / lengths[..., index])
            xi = self._noise.draw(channel_filter.state_size)
            state = self._states[index]
            self._states[index] = matvec(transition, state) + matvec(noise_factor, xi)
        return self.value

    def step_at(
        self, dt: ArrayLike, position_ned: ArrayLike, velocity_ned: ArrayLike
    ) -> NDArray[np.float64]:
        """:meth:`step` at a vehicle NED position [m] and velocity [m/s] (``batch + (3,)``)."""
        position = np.asarray(position_ned, dtype=float)
        altitude = self.parameters.altitude_offset - position[..., 2]
        return self.step(dt, altitude, self.airspeed_for(velocity_ned))
