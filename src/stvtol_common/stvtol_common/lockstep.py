"""Tick-indexed mailbox for lockstep nodes (docs/design.md §4), free of ROS.

Each input stream delivers samples stamped with a tick index. The mailbox keeps at most one
sample per (stream, tick), reports when every required stream holds the current tick, and
counts what does not fit: duplicates (a second sample for a tick) and late samples (for a tick
that is already done). No sample is ever reused for another tick.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass
class StreamCounters:
    """What a stream delivered: accepted, duplicate and late samples."""

    accepted: int = 0
    duplicates: int = 0
    late: int = 0


@dataclass
class TickMailbox:
    """Collects one sample per required stream for the current tick."""

    streams: tuple[str, ...]
    current_tick: int = 0
    max_ahead: int = 1000
    _slots: dict[str, dict[int, Any]] = field(default_factory=dict)
    counters: dict[str, StreamCounters] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.streams = tuple(self.streams)
        self._slots = {name: {} for name in self.streams}
        self.counters = {name: StreamCounters() for name in self.streams}

    def put(self, stream: str, tick: int, value: Any) -> str | None:
        """Store ``value`` for ``tick``; returns why it was refused, or None when stored."""
        slots = self._slots[stream]
        counters = self.counters[stream]
        if tick < self.current_tick:
            counters.late += 1
            return f"late sample on {stream} for tick {tick} (now at tick {self.current_tick})"
        if tick in slots:
            counters.duplicates += 1
            return f"duplicate sample on {stream} for tick {tick}"
        if tick > self.current_tick + self.max_ahead:
            counters.late += 1
            return (f"sample on {stream} for tick {tick} is too far ahead of tick "
                    f"{self.current_tick}")
        slots[tick] = value
        counters.accepted += 1
        return None

    def missing(self) -> list[str]:
        """Streams that have no sample yet for the current tick."""
        return [name for name in self.streams if self.current_tick not in self._slots[name]]

    def ready(self) -> bool:
        """True when every stream holds a sample for the current tick."""
        return not self.missing()

    def take(self) -> dict[str, Any]:
        """Pop the current tick's samples (all streams must be ready) and advance one tick."""
        missing = self.missing()
        if missing:
            raise RuntimeError(f"tick {self.current_tick} is missing {missing}")
        samples = {name: self._slots[name].pop(self.current_tick) for name in self.streams}
        self.current_tick += 1
        return samples
