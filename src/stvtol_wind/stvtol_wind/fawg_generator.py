"""Fan-array wind generator: profile program → 10 Hz fan commands → fan lag → flow
(docs/design.md §6 "Fan-array wind generator", §4 timing).

Time is integer nanoseconds of sim time (the lockstep stamps). Commands are issued on the
absolute grid t_n = n·T_cmd (T_cmd = 1/command_rate, 100 ms at 10 Hz) and held until the next
one; the duty of fan (j, c) at t_n is

    duty = clip(U_target(t_n − t_start, j) · (1 + ε_{j,c}) / U_max, 0, 1)

with U_target from the profile (:mod:`stvtol_wind.fawg_profile`), ε the optional per-fan
turbulence (an OU process per fan and batch row, std = intensity, advanced by T_cmd at each
command; the row's own generator, :mod:`stvtol_wind.noise`), U_max the outlet speed at full
duty (duty ↦ speed is linear: assumed). While stopped the duty is 0. Between commands the
fans follow with their spin-up lag (:mod:`stvtol_wind.fawg_fans`) and the flow model
(:mod:`stvtol_wind.fawg_flow`) gives the wind at any point from the current outlet speeds.
The duty, the spin-up and the flow are compiled kernels (:mod:`stvtol_wind.kernels.fawg`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_wind.checks import positive
from stvtol_wind.fawg_fans import FanSpinUp
from stvtol_wind.fawg_flow import DEFAULT_SPREAD_RATE, FanJetFlow
from stvtol_wind.fawg_geometry import FanArrayGeometry
from stvtol_wind.fawg_profile import Profile
from stvtol_wind.kernels.fawg import duty_rows
from stvtol_wind.noise import RowNormals
from stvtol_wind.ou import OrnsteinUhlenbeck

NANOSECONDS_PER_SECOND = 1_000_000_000


@dataclass(frozen=True)
class FanArraySettings:
    """U_max [m/s] > 0 (assumed 10 m/s), spin-up τ [s] ≥ 0, jet spread rate k > 0,
    command rate [Hz] > 0 (10 Hz, paper §4.3)."""

    max_outlet_speed: float = 10.0
    spin_up_time_constant: float = 0.3
    spread_rate: float = DEFAULT_SPREAD_RATE
    command_rate_hz: float = 10.0

    def __post_init__(self) -> None:
        positive("max_outlet_speed", self.max_outlet_speed)
        positive("command_rate_hz", self.command_rate_hz)
        positive("spread_rate", self.spread_rate)
        if not self.spin_up_time_constant >= 0.0:
            raise ValueError(
                f"spin_up_time_constant = {self.spin_up_time_constant!r} must be >= 0"
            )

    @property
    def command_period_ns(self) -> int:
        """T_cmd in integer nanoseconds."""
        return round(NANOSECONDS_PER_SECOND / self.command_rate_hz)


@dataclass(frozen=True)
class FanCommand:
    """One command: its sim time [ns] and the duties (batch + (R, C)), 0..1."""

    time_ns: int
    duty: NDArray[np.float64]


class FanArrayWindGenerator:
    """Batch of FAWG models sharing one sim clock; ``seeds`` give the batch shape."""

    def __init__(
        self,
        geometry: FanArrayGeometry,
        profile: Profile,
        settings: FanArraySettings,
        seeds: ArrayLike = 0,
        start_ns: int | None = 0,
    ) -> None:
        self.geometry = geometry
        self.profile = profile
        self.settings = settings
        self.flow = FanJetFlow(geometry, settings.spread_rate)
        noise = RowNormals(seeds)
        self.batch_shape = noise.batch_shape
        grid = (geometry.rows, geometry.cols)
        self.fans = FanSpinUp(self.batch_shape + grid, settings.spin_up_time_constant)
        self._turbulence: OrnsteinUhlenbeck | None = None
        if profile.turbulence.intensity > 0.0:
            self._turbulence = OrnsteinUhlenbeck(
                profile.turbulence.intensity,
                profile.turbulence.time_constant,
                noise,
                width=geometry.fan_count,
            )
        self.duty = np.zeros(self.batch_shape + grid)
        self.start_ns: int | None = start_ns
        self.time_ns: int | None = None
        self._next_command_index = 0
        self.saturated_commands = 0

    @property
    def running(self) -> bool:
        """True while the profile program is running."""
        return self.start_ns is not None

    def start(self, time_ns: int) -> None:
        """(Re)start the profile from its beginning at sim time ``time_ns``."""
        self.start_ns = int(time_ns)

    def stop(self) -> None:
        """Stop the program: the following commands are 0 (the fans spin down with their lag)."""
        self.start_ns = None

    def profile_time(self, time_ns: int) -> float | None:
        """Profile time [s] at sim time ``time_ns``, or ``None`` when stopped / not yet started."""
        if self.start_ns is None or time_ns < self.start_ns:
            return None
        return (time_ns - self.start_ns) / NANOSECONDS_PER_SECOND

    def _command(self, time_ns: int) -> NDArray[np.float64]:
        grid = self.batch_shape + (self.geometry.rows, self.geometry.cols)
        profile_time = self.profile_time(time_ns)
        if self._turbulence is not None and self._next_command_index > 0:
            self._turbulence.step(self.settings.command_period_ns / NANOSECONDS_PER_SECOND)
        if profile_time is None:
            return np.zeros(grid)
        target = self.profile.target_speeds(
            profile_time, self.geometry.row_height_fraction(), self.geometry.cols
        )
        rows = int(np.prod(self.batch_shape, dtype=np.int64))
        if self._turbulence is not None:
            turbulence = np.ascontiguousarray(self._turbulence.value.reshape(rows, -1))
        else:
            turbulence = np.zeros((rows, self.geometry.fan_count))
        duty = np.empty((rows, self.geometry.fan_count))
        if duty_rows(np.ascontiguousarray(target, dtype=float).reshape(-1), turbulence,
                     float(self.settings.max_outlet_speed), duty):
            self.saturated_commands += 1
        return duty.reshape(grid)

    def _integrate_fans(self, until_ns: int) -> None:
        if self.time_ns is not None and until_ns > self.time_ns:
            dt = (until_ns - self.time_ns) / NANOSECONDS_PER_SECOND
            self.fans.step(self.duty * self.settings.max_outlet_speed, dt)
        self.time_ns = until_ns if self.time_ns is None else max(self.time_ns, until_ns)

    def advance(self, time_ns: int) -> list[FanCommand]:
        """Advance the model to sim time ``time_ns`` (≥ the last time) and return the
        commands issued on the way (each at its own grid time, the fans integrated exactly
        between them). A time earlier than the current one raises ``ValueError``."""
        time_ns = int(time_ns)
        if self.time_ns is not None and time_ns < self.time_ns:
            raise ValueError(f"time {time_ns} ns is earlier than the model time {self.time_ns} ns")
        period = self.settings.command_period_ns
        if self.time_ns is None:
            self._next_command_index = -(-time_ns // period)  # first grid point ≥ time
            if self._next_command_index * period > time_ns:
                self.time_ns = time_ns
        issued: list[FanCommand] = []
        while self._next_command_index * period <= time_ns:
            command_ns = self._next_command_index * period
            self._integrate_fans(command_ns)
            self.duty = self._command(command_ns)
            issued.append(FanCommand(command_ns, self.duty.copy()))
            self._next_command_index += 1
        self._integrate_fans(time_ns)
        return issued

    @property
    def outlet_speeds(self) -> NDArray[np.float64]:
        """Current fan outlet speeds [m/s], batch + (R, C)."""
        return self.fans.speeds

    def wind_at(self, positions_ned: ArrayLike) -> NDArray[np.float64]:
        """Wind (NED, [m/s]) at ``positions_ned`` (batch + (3,)) from the current fan speeds."""
        return self.flow.wind_at(positions_ned, self.fans.speeds)
