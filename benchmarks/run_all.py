#!/usr/bin/env python3
"""``make bench``: the workspace's speed figures, measured side by side in one run.

Prints (not a test — nothing is asserted):

1. the core closed loop on the engine (paper_observers' graph, no ROS) per tick [µs] and its
   real-time factor, single run and a batch of 100 (per run);
2. the node graph in lockstep at 200 Hz, composed in one process and one process per node, each
   on rclpy's SingleThreadedExecutor and on its EventsExecutor — real-time factors;
3. mocap-to-command latency p50/p99 [ms] in real-time mode (from the recorder's receive times:
   each mocap pose to the first actuator command after it);
4. recorder throughput under a burst (``src/stvtol_bringup/benchmarks/recorder_burst.py``);
5. the per-package micro-benchmarks (control, mocap);
6. the Monte Carlo campaign loop;
7. the CPU one delivered Odometry costs a subscriber process: rclpy's message conversion vs
   the nodes' rosbags decoding (``stvtol_common.wire``) vs the raw bytes;
8. the messaging floor: the planned paper_fawg_hover graph with relay nodes that only forward
   pre-serialized bytes, against the real graph — CPU per tick and real-time factor
   (``src/stvtol_bringup/benchmarks/bench_plumbing.py``);
9. the Python each per-tick node spends per tick: a recorded run replayed into its
   subscription callbacks, no DDS delivery (``src/stvtol_bringup/benchmarks/
   bench_node_replay.py``).

    .venv/bin/python benchmarks/run_all.py [--quick]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def core_closed_loop(batch: int, seconds: float) -> tuple[float, float]:
    """(µs per tick per run, real-time factor of the whole batch) of the closed loop on the
    engine (``stvtol_campaign.loop.run_batch``): paper_observers' graph — plant, lumped
    Dryden, mocap emulator and bridge, SCFO, ESMC — in the lockstep order, no ROS."""
    from stvtol_campaign.loop import run_batch
    from stvtol_campaign.planning import setup_for

    setup = setup_for("paper_observers", "ssmc", "scfo", {}, duration_s=seconds)
    seeds = list(range(1, batch + 1))
    run_batch(setup, seeds, n_ticks=5)  # warm-up (imports, kernel caches, first calls)
    started = time.perf_counter()
    traces = run_batch(setup, seeds)
    wall = time.perf_counter() - started
    return wall / float(traces.ticks.sum()) * 1e6, seconds / wall


def graph_rtf(composed: bool, executor_kind: str, seconds: float,
              realtime: bool = False) -> tuple[float, Path]:
    """Real-time factor of paper_observers through the graph; returns it and the bag."""
    from dataclasses import replace as dc_replace

    from stvtol_bringup.scenario import load_scenario, plan_run
    from stvtol_bringup.sim_cli import execute

    scenario = dc_replace(load_scenario("paper_observers"), duration_s=seconds)
    mode = f"{'composed' if composed else 'process'}-{executor_kind}"
    run_dir = Path(tempfile.mkdtemp(prefix=f"stvtol-bench-{mode}-"))
    plan = plan_run(scenario, run_dir, realtime=realtime, output=run_dir / "bag")
    plan.parameters["recorder"]["output"] = str(plan.output)
    outcome = execute(plan, run_dir, composed=composed, executor_kind=executor_kind,
                      show_progress=False)
    if not outcome.ok:
        print(f"    ({mode}: {outcome.reason})")
    return outcome.real_time_factor, run_dir / "bag"


def mocap_to_command_latency(bag: Path) -> tuple[float, float, int]:
    """p50, p99 [ms] and count, from the bag's receive (log) times."""
    from mcap.reader import make_reader

    poses, commands = [], []
    (mcap_file,) = bag.glob("*.mcap")
    with mcap_file.open("rb") as stream:
        for _, channel, message in make_reader(stream).iter_messages(
                topics=["/mocap/stvtol/pose", "/stvtol/actuators/command"]):
            (poses if channel.topic.startswith("/mocap") else commands).append(message.log_time)
    poses_ns, commands_ns = np.array(sorted(poses)), np.array(sorted(commands))
    index = np.searchsorted(commands_ns, poses_ns)
    valid = index < commands_ns.size
    latency = (commands_ns[index[valid]] - poses_ns[valid]) / 1e6
    if latency.size == 0:
        return float("nan"), float("nan"), 0
    return float(np.percentile(latency, 50)), float(np.percentile(latency, 99)), latency.size


def script(path: str, *args: str) -> str:
    """Run a package benchmark script, returning its output."""
    result = subprocess.run([sys.executable, str(ROOT / path), *args], capture_output=True,
                            text=True, timeout=900)
    return (result.stdout + result.stderr).strip()


def main() -> int:
    """Run every benchmark and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="shorter runs")
    args = parser.parse_args()
    seconds = 2.0 if args.quick else 5.0

    print("1. core closed loop on the engine (paper_observers: plant + lumped Dryden + mocap +"
          " bridge + SCFO + ESMC, no ROS), 200 Hz, 1 kHz RK4")
    single_us, single_rtf = core_closed_loop(1, seconds)
    batch_us, batch_rtf = core_closed_loop(100, seconds / 5)
    print(f"   single run:   {single_us:8.0f} µs/tick   real-time factor {single_rtf:6.2f}")
    print(f"   batch of 100: {batch_us:8.1f} µs/tick/run   ({single_us / batch_us:.0f}× cheaper per"
          f" run; batch real-time factor {batch_rtf:.2f})")

    print(f"2. node graph, paper_observers, lockstep 200 Hz, {seconds:g} s of sim time")
    rtf = {}
    for composed, executor_kind in ((True, "single"), (True, "events"), (False, "single"),
                                    (False, "events")):
        rtf[composed, executor_kind], _ = graph_rtf(composed, executor_kind, seconds)
        name = f"{'composed' if composed else 'one process per node'}, {executor_kind}"
        print(f"   {name:36s} real-time factor {rtf[composed, executor_kind]:5.2f}")
    for composed in (True, False):
        print(f"   EventsExecutor / SingleThreadedExecutor "
              f"({'composed' if composed else 'processes'}): "
              f"{rtf[composed, 'events'] / rtf[composed, 'single']:.2f}×")

    print("3. real-time mode (one process per node, EventsExecutor): mocap pose → actuator "
          "command latency")
    _, bag = graph_rtf(False, "events", seconds / 2, realtime=True)
    p50, p99, count = mocap_to_command_latency(bag)
    print(f"   p50 {p50:.2f} ms, p99 {p99:.2f} ms over {count} mocap samples")

    print("4. recorder burst")
    print("   " + script("src/stvtol_bringup/benchmarks/recorder_burst.py", "--messages",
                         "20000" if args.quick else "50000").replace("\n", "\n   "))
    print("5. package micro-benchmarks")
    print("   " + script("src/stvtol_control/benchmarks/bench_control.py").replace("\n", "\n   "))
    print("   " + script("src/stvtol_mocap_bridge/benchmarks/bench_mocap.py").replace("\n",
                                                                                      "\n   "))
    print("6. Monte Carlo campaigns\n   " + script("benchmarks/bench_campaign.py", *(["--quick"] if args.quick else [])).replace("\n", "\n   "))  # noqa: E501
    print("7. one delivery\n   " + script("src/stvtol_common/benchmarks/bench_delivery.py",
                                           "--messages", "1000" if args.quick else "3000"))
    print("8. messaging floor\n   " + script("src/stvtol_bringup/benchmarks/bench_plumbing.py",
                                               "--seconds", "2" if args.quick else "5")
          .replace("\n", "\n   "))
    print("9. node Python per tick\n   " + script(
        "src/stvtol_bringup/benchmarks/bench_node_replay.py", "--seconds",
        "2" if args.quick else "5").replace("\n", "\n   "))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
