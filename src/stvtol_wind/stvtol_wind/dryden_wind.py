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

The step is the compiled kernel :func:`stvtol_wind.kernels.dryden.dryden_step_rows`, called
for a batch and for one run alike (one run is a batch of one row); this class checks the
inputs, draws the normals and keeps the state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_wind.checks import finite, non_negative, positive
from stvtol_wind.kernels.dryden import (
    STATE_SIZE,
    DrydenConstants,
    dryden_inputs_rows,
    dryden_output_rows,
    dryden_start_rows,
    dryden_step_rows,
)
from stvtol_wind.mil8785c import low_altitude_scales
from stvtol_wind.noise import RowNormals
from stvtol_wind.shaping_filters import FIRST_ORDER, SECOND_ORDER, NormalisedFilter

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


def dryden_constants(parameters: DrydenWindParameters) -> DrydenConstants:
    """The step kernel's constants for ``parameters`` (filters from
    :class:`~stvtol_wind.shaping_filters.NormalisedFilter`, axes and mean wind as above)."""
    u_filter = NormalisedFilter(FIRST_ORDER)
    vw_filter = NormalisedFilter(SECOND_ORDER if parameters.shaping == DRYDEN else FIRST_ORDER)
    vw_c = np.zeros(2)
    vw_c[: vw_filter.state_size] = vw_filter.C[0]
    vw_s = np.zeros((2, 2))
    n = vw_filter.state_size
    vw_s[:n, :n] = vw_filter.stationary_factor()
    axes = parameters.turbulence_axes()
    mean = parameters.mean_wind_ned()
    return DrydenConstants(
        vw_order=int(n),
        wind_speed_20ft=float(parameters.wind_speed_20ft),
        min_airspeed=float(parameters.min_airspeed),
        altitude_offset=float(parameters.altitude_offset),
        mean_north=float(mean[0]), mean_east=float(mean[1]), mean_down=float(mean[2]),
        cos_chi=float(axes[0, 0]), sin_chi=float(axes[1, 0]),
        c_u=float(u_filter.C[0, 0]), c_vw0=float(vw_c[0]), c_vw1=float(vw_c[1]),
        s_u=float(u_filter.stationary_factor()[0, 0]),
        s_vw00=float(vw_s[0, 0]), s_vw01=float(vw_s[0, 1]),
        s_vw10=float(vw_s[1, 0]), s_vw11=float(vw_s[1, 1]),
    )


class DrydenWind:
    """Batch of Dryden wind generators; ``seeds`` int or array (its shape = batch shape).

    ``altitude_m`` sets the initial σ (stationary start at that altitude), broadcastable to
    the batch shape.
    """

    def __init__(
        self, parameters: DrydenWindParameters, seeds: ArrayLike, altitude_m: ArrayLike = 10.0
    ) -> None:
        self.parameters = parameters
        self._constants = dryden_constants(parameters)
        self._noise = RowNormals(seeds)
        self.batch_shape = self._noise.batch_shape
        rows = self._noise.size
        #: Normals per step (u, v, w filter states).
        self._draws = 1 + 2 * self._constants.vw_order
        self._state = np.zeros((rows, STATE_SIZE))
        dryden_start_rows(self._constants, self._draw(), self._state)
        scales = low_altitude_scales(
            np.broadcast_to(np.asarray(altitude_m, dtype=float), self.batch_shape),
            parameters.wind_speed_20ft,
        )
        self._sigmas = np.ascontiguousarray(scales.sigmas.reshape(rows, 3))
        self._turbulence = np.empty((rows, 3))
        self._wind = np.empty((rows, 3))
        self._altitude = np.empty(rows)
        self._airspeed = np.empty(rows)
        dryden_output_rows(self._constants, self._state, self._sigmas, self._turbulence,
                           self._wind)

    def _draw(self) -> NDArray[np.float64]:
        """The next normals of every row, (B, n_u + n_v + n_w), in the draw order u, v, w."""
        return np.ascontiguousarray(
            self._noise.draw(self._draws).reshape(self._noise.size, self._draws))

    def _rows(self, values: ArrayLike) -> NDArray[np.float64]:
        """``values`` broadcast to the batch shape as a C-contiguous (B,) array."""
        return np.ascontiguousarray(
            np.broadcast_to(np.asarray(values, dtype=float), self.batch_shape).reshape(-1))

    def set_parameters(self, parameters: DrydenWindParameters) -> None:
        """Change W₂₀, mean wind, V_min or offset at runtime (the shaping cannot change)."""
        if parameters.shaping != self.parameters.shaping:
            raise ValueError("shaping cannot change after construction")
        self.parameters = parameters
        self._constants = dryden_constants(parameters)
        self._turbulence = np.empty_like(self._turbulence)
        self._wind = np.empty_like(self._wind)
        dryden_output_rows(self._constants, self._state, self._sigmas, self._turbulence,
                           self._wind)

    @property
    def turbulence(self) -> NDArray[np.float64]:
        """Current (u, v, w) turbulence along the mean-wind axes [m/s], ``batch + (3,)``."""
        return self._turbulence.reshape(self.batch_shape + (3,))

    @property
    def value(self) -> NDArray[np.float64]:
        """Current total wind in NED [m/s] (mean + rotated turbulence), ``batch + (3,)``."""
        return self._wind.reshape(self.batch_shape + (3,))

    def airspeed_for(self, vehicle_velocity_ned: ArrayLike) -> NDArray[np.float64]:
        """V = max(‖v_vehicle − W_mean‖, V_min) [m/s] for NED velocities ``batch + (3,)``."""
        velocity = np.asarray(vehicle_velocity_ned, dtype=float)
        shape = velocity.shape[:-1]
        flat = np.ascontiguousarray(velocity.reshape(-1, 3))
        altitude, airspeed = np.empty(len(flat)), np.empty(len(flat))
        dryden_inputs_rows(self._constants, flat, flat, altitude, airspeed)
        return airspeed.reshape(shape)

    def _advance(self, dt: ArrayLike, altitude: NDArray[np.float64],
                 airspeed: NDArray[np.float64]) -> NDArray[np.float64]:
        """The step kernel on (B,) altitude and airspeed already checked finite."""
        dt_array = np.asarray(dt, dtype=float)
        if not np.all(np.isfinite(dt_array)) or np.any(dt_array < 0.0):
            raise ValueError(f"dt = {dt!r} s must be finite and >= 0")
        self._turbulence = np.empty_like(self._turbulence)
        self._wind = np.empty_like(self._wind)
        dryden_step_rows(self._constants, self._state, self._rows(dt_array), altitude, airspeed,
                         self._draw(), self._sigmas, self._turbulence, self._wind)
        return self.value

    def step(self, dt: ArrayLike, altitude_m: ArrayLike, airspeed: ArrayLike) -> NDArray:
        """Advance by Δt [s] at altitude h [m] and airspeed V [m/s]; return the NED wind.

        h and V (floored to V_min) hold over the step; σ and L are evaluated at h.
        """
        speed = np.asarray(airspeed, dtype=float)
        if not np.all(np.isfinite(speed)):
            raise ValueError(f"airspeed = {airspeed!r} m/s must be finite")
        altitude = self._rows(altitude_m)
        if not np.all(np.isfinite(altitude)):
            raise ValueError(f"altitude = {altitude_m!r} m must be finite")
        return self._advance(dt, altitude, self._rows(speed))

    def step_at(
        self, dt: ArrayLike, position_ned: ArrayLike, velocity_ned: ArrayLike
    ) -> NDArray[np.float64]:
        """:meth:`step` at a vehicle NED position [m] and velocity [m/s] (``batch + (3,)``)."""
        rows = self._noise.size
        position = np.ascontiguousarray(
            np.broadcast_to(np.asarray(position_ned, dtype=float), self.batch_shape + (3,))
            .reshape(rows, 3))
        velocity = np.ascontiguousarray(
            np.broadcast_to(np.asarray(velocity_ned, dtype=float), self.batch_shape + (3,))
            .reshape(rows, 3))
        dryden_inputs_rows(self._constants, position, velocity, self._altitude, self._airspeed)
        if not np.all(np.isfinite(self._airspeed)):
            raise ValueError(f"airspeed = {self._airspeed!r} m/s must be finite")
        if not np.all(np.isfinite(self._altitude)):
            raise ValueError(f"altitude = {self._altitude!r} m must be finite")
        return self._advance(dt, self._altitude, self._airspeed)
