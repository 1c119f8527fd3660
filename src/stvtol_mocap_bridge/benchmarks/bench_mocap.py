"""Benchmark of the mocap cores: per-sample cost of the emulator (batch 1 and batch 256, per run)
and of the bridge estimator. Prints figures; asserts nothing (speed is not a test)."""

from __future__ import annotations

import time

import numpy as np

from stvtol_common.frames import pitch_to_quaternion
from stvtol_mocap_bridge.emulator_core import EmulatorConfig, MocapEmulator
from stvtol_mocap_bridge.pose_estimator import MocapPoseEstimator

PERIOD_NS = 5_000_000


def bench_emulator(batch: int, ticks: int) -> float:
    """Seconds per tick per run."""
    emulator = MocapEmulator(EmulatorConfig(), seeds=list(range(batch)))
    position = np.zeros((batch, 3))
    quaternion = np.broadcast_to(pitch_to_quaternion(np.pi / 2), (batch, 4))
    start = time.perf_counter()
    for k in range(ticks):
        emulator.step(k, k * PERIOD_NS, position, quaternion)
    return (time.perf_counter() - start) / ticks / batch


def bench_estimator(samples: int) -> float:
    """Seconds per accepted sample."""
    emulator = MocapEmulator(EmulatorConfig(), seeds=0)
    released = [s for k in range(samples)
                for s in emulator.step(k, k * PERIOD_NS, np.zeros(3), pitch_to_quaternion(1.5))]
    estimator = MocapPoseEstimator()
    start = time.perf_counter()
    for sample in released:
        estimator.update(sample.stamp_ns, sample.position[0], sample.quaternion_xyzw[0])
    return (time.perf_counter() - start) / len(released)


def main() -> None:
    """Print the figures (µs)."""
    print(f"mocap_emulator core, batch 1:   {bench_emulator(1, 2000) * 1e6:8.1f} µs/tick/run")
    print(f"mocap_emulator core, batch 256: {bench_emulator(256, 100) * 1e6:8.1f} µs/tick/run")
    print(f"bridge estimator:               {bench_estimator(2000) * 1e6:8.1f} µs/sample")


if __name__ == "__main__":
    main()
