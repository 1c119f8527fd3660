"""Lockstep tick clock (docs/design.md §4): tick k has sim time t_k = k·Δt, stamped exactly.

Stamps are built from integer nanoseconds (k·Δt_ns) so that every node derives the same stamp
for the same tick and matching by stamp is exact.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

from builtin_interfaces.msg import Time

NANOSECONDS_PER_SECOND = 1_000_000_000


def stamp_to_nanoseconds(stamp: Time) -> int:
    """Integer nanoseconds of a ``builtin_interfaces/Time``."""
    return int(stamp.sec) * NANOSECONDS_PER_SECOND + int(stamp.nanosec)


def nanoseconds_to_stamp(nanoseconds: int) -> Time:
    """``builtin_interfaces/Time`` for integer nanoseconds (≥ 0)."""
    sec, nanosec = divmod(int(nanoseconds), NANOSECONDS_PER_SECOND)
    return Time(sec=sec, nanosec=nanosec)


def stamp_to_seconds(stamp: Time) -> float:
    """Seconds (float) of a stamp."""
    return stamp_to_nanoseconds(stamp) / NANOSECONDS_PER_SECOND


@dataclass(frozen=True)
class TickClock:
    """Maps tick indices to stamps and back for a control rate in Hz."""

    rate_hz: float

    def __post_init__(self) -> None:
        if not self.rate_hz > 0.0:
            raise ValueError(f"control rate must be > 0 Hz, got {self.rate_hz}")

    @cached_property
    def period_ns(self) -> int:
        """Δt in integer nanoseconds (computed once: nodes ask for it several times a tick)."""
        return round(NANOSECONDS_PER_SECOND / self.rate_hz)

    @property
    def period_s(self) -> float:
        """Δt in seconds, exactly ``period_ns`` / 1e9."""
        return self.period_ns / NANOSECONDS_PER_SECOND

    def stamp(self, tick: int) -> Time:
        """Stamp of tick ``tick``: t_k = k·Δt."""
        return nanoseconds_to_stamp(tick * self.period_ns)

    def seconds(self, tick: int) -> float:
        """t_k in seconds."""
        return tick * self.period_ns / NANOSECONDS_PER_SECOND

    def tick_of(self, stamp: Time) -> int | None:
        """The tick a stamp belongs to, or ``None`` when it is not exactly on a tick."""
        return self.tick_of_nanoseconds(stamp_to_nanoseconds(stamp))

    def tick_of_nanoseconds(self, nanoseconds: int) -> int | None:
        """The tick of a stamp given in integer nanoseconds, or ``None`` off the tick grid."""
        tick, remainder = divmod(nanoseconds, self.period_ns)
        return tick if remainder == 0 else None
