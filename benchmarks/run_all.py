#!/usr/bin/env python3
"""``make bench``: the workspace's speed figures, measured side by side in one run.

Prints (not a test — nothing is asserted):

1. the core closed loop on the engine (paper_observers' graph, no ROS) per tick [µs] and its
   real-time factor, single run and a batch of 100 (per run);
2. the node graph in lockstep at 200 Hz, composed in one process and one process per node, each
   on rclpy's SingleThreadedExecutor and on its EventsExecutor — real-time factors;
3. paper_fawg_hover in real-time mode, one process per node: each mocap capture to the first
   actuator command computed from it, p50/p99 [ms], from the DDS publish times of the samples
   with the clock checks, and the flight stack's (bridge, observer, controller) CPU per tick
   (``src/stvtol_bringup/benchmarks/latency_probe.py``);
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
   bench_node_replay.py``);
10. the real-time acceptance run of issue 19: item 3's measurement over 90 s of
    paper_fawg_hover while a second graph (the same scenario in lockstep) loads the machine.

    .venv/bin/python benchmarks/run_all.py [--quick] [--items N …]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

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


def realtime_flight_stack(seconds: float, load: bool = False,
                          scenario_name: str = "paper_fawg_hover", record: bool = True,
                          load_off_chain_core: bool = True) -> dict:
    """A real-time run of ``scenario_name``, one process per node (EventsExecutor), measured
    by ``src/stvtol_bringup/benchmarks/latency_probe.py`` from DDS publish times: capture →
    command latency with its clock checks, the flight stack's CPU per tick; the plant's
    failsafe trips and overruns and the ticks without a command from the bag. ``load``: a
    second graph (the same scenario in lockstep, its own domain) runs meanwhile, on the world's
    cores only when ``load_off_chain_core`` (the capture chain's core kept free of other work,
    as a vehicle keeps its flight stack's; ``stvtol_bringup.scheduling.realtime_cpus``), else
    wherever the scheduler puts it."""
    import json
    import os
    import threading
    from dataclasses import replace as dc_replace

    sys.path.insert(0, str(ROOT / "src/stvtol_bringup/benchmarks"))
    from latency_probe import analyse

    from stvtol_bringup.scenario import load_scenario, plan_run
    from stvtol_bringup.scheduling import realtime_cpus
    from stvtol_bringup.sim_cli import execute
    from stvtol_common.domain import reserve_domain_id

    scenario = dc_replace(load_scenario(scenario_name), duration_s=seconds)
    if not record:  # no recorder: the probe's own record is the measurement
        scenario = dc_replace(scenario, nodes={name: values for name, values in
                                               scenario.nodes.items() if name != "recorder"})
    run_dir = Path(tempfile.mkdtemp(prefix="stvtol-bench-realtime-"))
    plan = plan_run(scenario, run_dir, realtime=True, output=run_dir / "bag")
    if record:
        plan.parameters["recorder"]["output"] = str(plan.output)
    reservation = reserve_domain_id()
    environment = dict(os.environ, ROS_DOMAIN_ID=str(reservation.domain_id),
                       ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    record_path = run_dir / "probe.json"
    probe = subprocess.Popen(
        [sys.executable, str(ROOT / "src/stvtol_bringup/benchmarks/latency_probe.py"),
         "--run-dir", str(run_dir), "--out", str(record_path)],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=environment, text=True)
    loader = None
    load_outcome: list = []
    try:
        probe.stdout.readline()  # "ready": subscribed
        if load:
            load_dir = Path(tempfile.mkdtemp(prefix="stvtol-bench-load-"))
            load_plan = plan_run(dc_replace(load_scenario(scenario_name),
                                            duration_s=seconds * 2), load_dir,
                                 output=load_dir / "bag")
            load_plan.parameters["recorder"]["output"] = str(load_plan.output)
            stop_load = threading.Event()
            world_cpus = realtime_cpus("plant") if load_off_chain_core else None

            def run_load() -> None:
                if world_cpus:  # this thread's affinity, inherited by the processes it starts
                    os.sched_setaffinity(0, world_cpus)
                load_outcome.append(execute(load_plan, load_dir, executor_kind="events",
                                            show_progress=False, stop=stop_load))

            loader = threading.Thread(target=run_load, daemon=True)
            loader.start()
            time.sleep(10.0)  # the load graph's nodes have started and it is ticking
        outcome = execute(plan, run_dir, composed=False, executor_kind="events",
                          show_progress=False, domain_id=reservation.domain_id)
    finally:
        probe.stdin.close()
        probe.wait(timeout=120)
        if loader is not None:
            stop_load.set()
            loader.join(timeout=60)
        reservation.release()
    figures = analyse(json.loads(record_path.read_text()),
                      int(plan.parameters["mocap_emulator"].get("latency_ticks", 0)))
    if record:
        figures.update(bag_counters(run_dir / "bag"))
    else:  # from the probe: its best-effort copy of the commands
        figures.update(bag_missed_ticks=figures["missed_ticks"], bag_ticks=figures["ticks"])
    figures["outcome"] = "completed" if outcome.ok else outcome.reason
    figures["load"] = (None if not load else
                       (load_outcome[0].reason if load_outcome else "still running"))
    return figures


def bag_counters(bag: Path) -> dict:
    """The plant's failsafe trips and overruns (its last status) and the ticks of ``/clock``
    without an actuator command, from the recorded bag."""
    from mcap.reader import make_reader

    from stvtol_common import wire
    from stvtol_common.timing import stamp_to_nanoseconds

    counters: dict[str, str] = {}
    clock, commands = set(), set()
    (mcap_file,) = bag.glob("*.mcap")
    with mcap_file.open("rb") as stream:
        for _, channel, message in make_reader(stream).iter_messages(
                topics=["/clock", "/stvtol/actuators/command", "/stvtol/plant/status"]):
            decoded = wire.TYPESTORE.deserialize_cdr(message.data, {
                "/clock": "rosgraph_msgs/msg/Clock",
                "/stvtol/actuators/command": "sensor_msgs/msg/JointState",
                "/stvtol/plant/status": "diagnostic_msgs/msg/DiagnosticArray"}[channel.topic])
            if channel.topic == "/clock":
                clock.add(stamp_to_nanoseconds(decoded.clock))
            elif channel.topic == "/stvtol/actuators/command":
                commands.add(stamp_to_nanoseconds(decoded.header.stamp))
            else:
                counters = {v.key: v.value for v in decoded.status[0].values}
    # The plant publishes /clock of tick k before the controller answers it: the last tick
    # has no command when the run ends, so ticks are counted up to the last command.
    last = max(commands, default=-1)
    return {"failsafe_trips": int(counters.get("failsafe_activations", -1)),
            "plant_overruns": int(counters.get("overruns", -1)),
            "bag_missed_ticks": sum(t not in commands for t in clock if t <= last),
            "bag_ticks": len(clock)}


def print_realtime(figures: dict) -> None:
    """Item 3/10's lines."""
    lat, cpu = figures["latency_ms"], figures["cpu_us_per_tick"]
    print(f"   outcome: {figures['outcome']}; {figures['bag_ticks']} ticks, failsafe trips "
          f"{figures['failsafe_trips']}, plant overruns {figures['plant_overruns']}, ticks "
          f"without a command {figures['bag_missed_ticks']}, commands after the plant's next "
          f"step {figures['late_commands']} of {figures['deadline_checked']}"
          + (f"; load graph: {figures['load']}" if figures["load"] is not None else ""))
    print(f"   capture → command (pose published → first command computed from it): p50 "
          f"{lat['p50']:.2f} ms, p99 {lat['p99']:.2f} ms, max {lat['max']:.2f} ms over "
          f"{figures['measured']} of {figures['captures']} captures ({figures['ambiguous']} "
          f"ambiguous, {figures['unmatched']} unmatched)")
    print(f"   clock checks: {figures['order_violations']} samples not published ≤ received ≤ "
          f"handled, {figures['causal_violations']} of {figures['causal_checked']} causal pairs "
          f"out of order; plant steps late vs its grid p99 "
          f"{figures['plant_step_late_ms']['p99']:.2f} ms, max "
          f"{figures['plant_step_late_ms']['max']:.2f} ms")
    total = sum(cpu.values())
    print("   flight stack CPU per tick: " + ", ".join(f"{n} {v:.0f}" for n, v in cpu.items())
          + f" µs; sum {total:.0f} µs of the 5 000 µs tick (the probe itself: "
            f"{figures['probe_cpu_us_per_tick']:.0f} µs per tick, with its start)")


def script(path: str, *args: str) -> str:
    """Run a package benchmark script, returning its output."""
    result = subprocess.run([sys.executable, str(ROOT / path), *args], capture_output=True,
                            text=True, timeout=900)
    return (result.stdout + result.stderr).strip()


def main() -> int:
    """Run every benchmark (or the ``--items`` given) and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="shorter runs")
    parser.add_argument("--items", type=int, nargs="+", metavar="N",
                        help="run only these items (default: all, 1–10)")
    parser.add_argument("--no-recorder", action="store_true",
                        help="items 3 and 10 without the recorder (its ≈ 20 subscriptions load "
                        "the 2 cores); counters from the probe")
    args = parser.parse_args()
    seconds = 2.0 if args.quick else 5.0
    wanted = set(args.items or range(1, 11))

    if 1 in wanted:
        print("1. core closed loop on the engine (paper_observers: plant + lumped Dryden + mocap"
              " + bridge + SCFO + ESMC, no ROS), 200 Hz, 1 kHz RK4")
        single_us, single_rtf = core_closed_loop(1, seconds)
        batch_us, batch_rtf = core_closed_loop(100, seconds / 5)
        print(f"   single run:   {single_us:8.0f} µs/tick   real-time factor {single_rtf:6.2f}")
        print(f"   batch of 100: {batch_us:8.1f} µs/tick/run   ({single_us / batch_us:.0f}× "
              f"cheaper per run; batch real-time factor {batch_rtf:.2f})")

    if 2 in wanted:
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

    if 3 in wanted:
        print(f"3. real-time mode, paper_fawg_hover, {seconds:g} s, one process per node "
              "(EventsExecutor), from DDS publish times")
        print_realtime(realtime_flight_stack(seconds, record=not args.no_recorder))

    if 4 in wanted:
        print("4. recorder burst")
        print("   " + script("src/stvtol_bringup/benchmarks/recorder_burst.py", "--messages",
                             "20000" if args.quick else "50000").replace("\n", "\n   "))
    if 5 in wanted:
        print("5. package micro-benchmarks")
        print("   " + script("src/stvtol_control/benchmarks/bench_control.py").replace(
            "\n", "\n   "))
        print("   " + script("src/stvtol_mocap_bridge/benchmarks/bench_mocap.py").replace(
            "\n", "\n   "))
    if 6 in wanted:
        print("6. Monte Carlo campaigns\n   " + script(
            "benchmarks/bench_campaign.py", *(["--quick"] if args.quick else [])).replace(
            "\n", "\n   "))
    if 7 in wanted:
        print("7. one delivery\n   " + script("src/stvtol_common/benchmarks/bench_delivery.py",
                                               "--messages", "1000" if args.quick else "3000"))
    if 8 in wanted:
        print("8. messaging floor\n   " + script(
            "src/stvtol_bringup/benchmarks/bench_plumbing.py", "--seconds",
            "2" if args.quick else "5").replace("\n", "\n   "))
    if 9 in wanted:
        print("9. node Python per tick\n   " + script(
            "src/stvtol_bringup/benchmarks/bench_node_replay.py", "--seconds",
            "2" if args.quick else "5").replace("\n", "\n   "))
    if 10 in wanted:
        acceptance_s = 10.0 if args.quick else 90.0
        print(f"10. real-time acceptance (issue 19): paper_fawg_hover, {acceptance_s:g} s in real "
              "time, one process per node, a second paper_fawg_hover graph in lockstep loading "
              "the machine; wanted: 0 failsafe trips, 0 ticks without a command, p99 < 2 ms")
        for off_chain_core, where in ((True, "on the world's cores, the capture chain's core "
                                       "kept free of other work"),
                                      (False, "wherever the scheduler puts it")):
            print(f"   the load graph {where}:")
            print_realtime(realtime_flight_stack(acceptance_s, load=True,
                                                 record=not args.no_recorder,
                                                 load_off_chain_core=off_chain_core))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
