"""Stream health: staleness within the bound, automatic recovery, rate and latency figures."""

from __future__ import annotations

import numpy as np
import pytest

from stvtol_common.frames import pitch_to_quaternion
from stvtol_mocap_bridge.emulator_core import EmulatorConfig, MocapEmulator
from stvtol_mocap_bridge.pose_estimator import MocapPoseEstimator
from stvtol_mocap_bridge.stream_health import StreamHealth, StreamState

PERIOD_NS = 5_000_000
TIMEOUT_NS = 100_000_000


def test_state_machine_boundaries():
    health = StreamHealth(TIMEOUT_NS)
    assert health.state is StreamState.STALE  # nothing received yet
    assert health.check(10 * TIMEOUT_NS) is None  # still stale, no event
    assert health.record_accepted(0, 0) is StreamState.OK
    assert health.check(TIMEOUT_NS) is None  # exactly at the timeout: still fresh
    assert health.check(TIMEOUT_NS + 1) is StreamState.STALE
    assert health.stale_events == 1 and health.recoveries == 0
    assert health.record_accepted(TIMEOUT_NS + PERIOD_NS, TIMEOUT_NS + PERIOD_NS) is \
        StreamState.OK
    assert health.recoveries == 1


def test_a_sample_older_than_the_timeout_on_arrival_keeps_the_stream_stale():
    health = StreamHealth(TIMEOUT_NS)
    assert health.record_accepted(0, 2 * TIMEOUT_NS) is None
    assert health.state is StreamState.STALE


def test_rate_and_latency_over_the_window():
    health = StreamHealth(TIMEOUT_NS, window_ns=1_000_000_000)
    latency_ns = 3 * PERIOD_NS
    for k in range(400):
        health.record_accepted(2 * k * PERIOD_NS, 2 * k * PERIOD_NS + latency_ns)
    assert health.rate_hz == pytest.approx(100.0, rel=1e-12)
    assert health.latency_mean_s == pytest.approx(0.015, rel=1e-12)
    assert health.latency_max_s == pytest.approx(0.015, rel=1e-12)


def test_invalid_settings_are_refused():
    with pytest.raises(ValueError, match="stale timeout"):
        StreamHealth(0)


@pytest.mark.parametrize("latency_ticks", [0, 3])
def test_dropout_goes_stale_within_the_bound_and_recovers(latency_ticks):
    # Lockstep loop: the mocap goes dark for captures in [1.0, 1.5) s. The bridge checks the
    # health on every tick (every /clock), so STALE must be reported at the first tick after
    # (last stamp + timeout), i.e. within timeout + one tick, and OK at the first delivery after.
    emulator = MocapEmulator(
        EmulatorConfig(latency_ticks=latency_ticks, dropout_windows_s=((1.0, 1.5),)), seeds=1)
    estimator = MocapPoseEstimator()
    health = StreamHealth(TIMEOUT_NS)
    events: list[tuple[int, StreamState]] = []
    last_before_gap = None
    for k in range(400):
        now = k * PERIOD_NS
        change = health.check(now)
        if change is not None:
            events.append((now, change))
        for sample in emulator.step(k, now, np.zeros(3), pitch_to_quaternion(np.pi / 2)):
            if not sample.delivered[0]:
                continue
            verdict, _ = estimator.update(sample.stamp_ns, sample.position[0],
                                          sample.quaternion_xyzw[0])
            assert verdict.accepted
            if sample.stamp_ns < 1_000_000_000:
                last_before_gap = sample.stamp_ns
            change = health.record_accepted(sample.stamp_ns, now)
            if change is not None:
                events.append((now, change))
    states = [state for _, state in events]
    assert states == [StreamState.OK, StreamState.STALE, StreamState.OK]
    stale_at = events[1][0]
    assert last_before_gap + TIMEOUT_NS < stale_at <= last_before_gap + TIMEOUT_NS + PERIOD_NS
    recovered_at = events[2][0]
    assert recovered_at == 1_500_000_000 + latency_ticks * PERIOD_NS
    assert health.stale_events == 1 and health.recoveries == 1
    assert estimator.counters.dropouts == 100 and estimator.counters.resets == 2
