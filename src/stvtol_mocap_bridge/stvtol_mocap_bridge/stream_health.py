"""Rate, latency and staleness of one mocap stream (what ``/stvtol/mocap/status`` reports).

Times are integer nanoseconds on the node's clock (sim time from ``/clock`` when
``use_sim_time``). The stream is ``STALE`` when the newest accepted sample is older than the
timeout, age = now − stamp_last_accepted > ``stale_timeout``, and ``OK`` otherwise; it starts
``STALE`` (nothing received yet). Staleness is judged on the sample's capture stamp, not its
arrival, so a stream arriving late by more than the timeout is stale too. Recovery is
automatic: the first accepted sample younger than the timeout makes it ``OK`` again.

The caller evaluates :meth:`StreamHealth.check` on every clock advance (each ``/clock`` message
in sim time, a periodic timer in real time), so a stale stream is reported at most one check
period after the timeout expires.

Rate = (n − 1)/(t_last − t_first) over the accepted stamps of the last ``window`` of stamp time;
latency = arrival time − stamp per accepted sample, mean and maximum over the same window.
"""

from __future__ import annotations

from collections import deque
from enum import StrEnum


class StreamState(StrEnum):
    """Freshness of the stream."""

    OK = "OK"
    STALE = "STALE"


class StreamHealth:
    """Staleness state machine plus windowed rate and latency statistics."""

    def __init__(self, stale_timeout_ns: int, window_ns: int = 1_000_000_000) -> None:
        if stale_timeout_ns <= 0 or window_ns <= 0:
            raise ValueError(
                f"stale timeout ({stale_timeout_ns} ns) and window ({window_ns} ns) must be > 0")
        self.stale_timeout_ns = int(stale_timeout_ns)
        self.window_ns = int(window_ns)
        self.state = StreamState.STALE
        self.stale_events = 0  # OK → STALE transitions
        self.recoveries = 0  # STALE → OK transitions after the first OK
        self.last_stamp_ns: int | None = None
        self._ever_ok = False
        self._samples: deque[tuple[int, int]] = deque()  # (stamp, latency)

    def record_accepted(self, stamp_ns: int, arrival_ns: int) -> StreamState | None:
        """Note an accepted sample; returns the new state when it changed, else ``None``."""
        self.last_stamp_ns = int(stamp_ns)
        self._samples.append((int(stamp_ns), int(arrival_ns) - int(stamp_ns)))
        while self._samples and self._samples[0][0] < stamp_ns - self.window_ns:
            self._samples.popleft()
        return self.check(arrival_ns)

    def age_ns(self, now_ns: int) -> int | None:
        """now − stamp of the newest accepted sample, or ``None`` before the first."""
        return None if self.last_stamp_ns is None else int(now_ns) - self.last_stamp_ns

    def check(self, now_ns: int) -> StreamState | None:
        """Re-evaluate freshness at ``now_ns``; returns the new state on a transition."""
        age = self.age_ns(now_ns)
        fresh = age is not None and age <= self.stale_timeout_ns
        new_state = StreamState.OK if fresh else StreamState.STALE
        if new_state is self.state:
            return None
        if new_state is StreamState.STALE:
            self.stale_events += 1
        elif self._ever_ok:
            self.recoveries += 1
        self._ever_ok = self._ever_ok or new_state is StreamState.OK
        self.state = new_state
        return new_state

    @property
    def rate_hz(self) -> float:
        """Accepted-sample rate over the window [Hz] (0 with fewer than two samples)."""
        if len(self._samples) < 2:
            return 0.0
        span = self._samples[-1][0] - self._samples[0][0]
        return (len(self._samples) - 1) * 1e9 / span if span > 0 else 0.0

    @property
    def latency_mean_s(self) -> float:
        """Mean arrival − stamp over the window [s] (0 without samples)."""
        if not self._samples:
            return 0.0
        return sum(latency for _, latency in self._samples) / len(self._samples) / 1e9

    @property
    def latency_max_s(self) -> float:
        """Largest arrival − stamp over the window [s] (0 without samples)."""
        return max((latency for _, latency in self._samples), default=0) / 1e9
