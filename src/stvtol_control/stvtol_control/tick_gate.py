"""Which measurement a lockstep tick waits for (ROS-free; docs/design.md §4).

The observer and the PID are triggered by ``/stvtol/imu`` (every tick) but need the mocap
odometry, which may run at a divisor of the tick rate and with a latency. With divisor n and
latency ℓ ticks the mocap publishes at tick k the capture of tick k − ℓ when (k − ℓ) mod n = 0,
so tick k waits for an odometry stamped t_{k−ℓ} exactly then (divisor 0 = never wait: take the
newest odometry that has arrived). A wait that exceeds the wall-clock timeout (a dropout)
proceeds without it (prediction only) and is counted.
"""

from __future__ import annotations

from dataclasses import dataclass

#: Wall-time period [s] at which a lockstep node re-checks the wait timeouts of a tick it holds
#: (``odom_wait_timeout_s`` 0.2 s, ``command_wait_timeout_s`` 0.5 s: 50 ms is their resolution).
#: Ticks are processed when their last input arrives; this poll only ends waits. Every poll
#: costs a full executor wait cycle, so it is not faster than it needs to be.
TIMEOUT_POLL_S = 0.05


@dataclass(frozen=True)
class OdomSchedule:
    """Expected odometry: divisor n (0 = do not wait), latency ℓ [ticks]."""

    divisor: int = 1
    latency_ticks: int = 0

    def __post_init__(self) -> None:
        if self.divisor < 0 or self.latency_ticks < 0:
            raise ValueError(f"odometry divisor {self.divisor} and latency {self.latency_ticks} "
                             "must be ≥ 0")

    def expected_capture_tick(self, tick: int) -> int | None:
        """Capture tick of the odometry that tick ``tick`` waits for, or None."""
        if self.divisor == 0:
            return None
        capture = tick - self.latency_ticks
        if capture < 0 or capture % self.divisor:
            return None
        return capture
