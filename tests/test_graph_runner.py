"""The graph runner end to end over real DDS: determinism, modes, failures (issue 7)."""

from __future__ import annotations

import threading
import time

import pytest
import yaml
from graph_helpers import make_plan, payloads, run

from stvtol_bringup.scenario import ScenarioError, load_scenario

pytestmark = pytest.mark.ros


def test_same_seed_gives_byte_identical_bags(tmp_path):
    bags = []
    for name in ("a", "b"):
        plan = make_plan("paper_observers", tmp_path / name, duration_s=1.0, seed=4)
        outcome = run(plan, tmp_path / name)
        assert outcome.ok, outcome.reason
        bags.append(payloads(tmp_path / name / "bag"))
    first, second = bags
    assert set(first) == set(second)
    assert len(first["/stvtol/ground_truth/odom"]) == 200  # one per tick, none lost
    for topic in first:
        assert first[topic] == second[topic], f"{topic} differs between two runs of seed 4"


def test_different_seed_changes_the_run(tmp_path):
    results = []
    for seed in (1, 2):
        plan = make_plan("paper_observers", tmp_path / str(seed), duration_s=0.5, seed=seed)
        assert run(plan, tmp_path / str(seed)).ok
        results.append(payloads(tmp_path / str(seed) / "bag")["/wind/dryden/lumped"])
    assert results[0] != results[1]


def test_process_mode_equals_composed_mode(tmp_path):
    # Composed on the SingleThreadedExecutor vs one process per node, on either executor.
    runs = {"composed": (True, "single"), "process": (False, "single"),
            "process_events": (False, "events")}
    plans = {}
    for mode, (composed, executor_kind) in runs.items():
        plan = make_plan("paper_observers", tmp_path / mode, duration_s=1.0, seed=3)
        outcome = run(plan, tmp_path / mode, composed=composed, executor_kind=executor_kind)
        assert outcome.ok, outcome.reason
        plans[mode] = payloads(tmp_path / mode / "bag", canonical=True)
    for mode in ("process", "process_events"):
        assert set(plans["composed"]) == set(plans[mode])
        for topic, messages in plans["composed"].items():
            if topic in ("/stvtol/mocap/status", "/stvtol/controller/status"):
                # Arrival-order diagnostics: the bridge's latency figure is measured against
                # the newest /clock it has taken, and the controller counts an IMU sample that
                # arrives after its tick was processed (ESMC does not wait for it) as rejected.
                assert len(messages) == len(plans[mode][topic])
                continue
            assert messages == plans[mode][topic], f"{topic} differs: composed vs {mode}"
        # Every process wrote its parameters file and log; the end of the run is no error.
        log = (tmp_path / mode / "logs" / "plant.log").read_text()
        assert "run complete" in log and "FATAL" not in log and "Traceback" not in log
    params = yaml.safe_load((tmp_path / "process" / "params" / "observer.yaml").read_text())
    assert params["observer"]["ros__parameters"]["kind"] == "scfo"


def test_killing_a_node_ends_the_run_with_its_name_and_a_readable_bag(tmp_path):
    from stvtol_bringup import launch

    plan = make_plan("paper_observers", tmp_path / "kill", duration_s=30.0)
    graphs = []
    original = launch.ProcessGraph.start

    def start(self):
        original(self)
        graphs.append(self)

    launch.ProcessGraph.start = start
    try:
        killer = threading.Thread(target=_kill_when_running,
                                  args=(graphs, "observer", tmp_path / "kill" / "bag"))
        killer.start()
        outcome = run(plan, tmp_path / "kill", composed=False)
        killer.join()
    finally:
        launch.ProcessGraph.start = original
    assert outcome.status == 1
    # The observer runs in the flight stack's process: the run names that process and its nodes.
    assert ("process 'flight_stack' (controller, observer, bridge) exited with status -9"
            in outcome.reason)
    recorded = payloads(tmp_path / "kill" / "bag")  # complete MCAP: summary readable
    assert len(recorded["/stvtol/ground_truth/odom"]) > 10
    assert all(p.poll() is not None for p in graphs[0].processes.values())  # nothing left


def _kill_when_running(graphs, name, bag, timeout=90.0):
    """SIGKILL ``name`` once the recorder has flushed some ticks to the bag."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        files = list(bag.glob("*.mcap"))
        if graphs and files and files[0].stat().st_size > 100_000:
            graphs[0].kill(name)
            return
        time.sleep(0.1)


def test_a_node_that_cannot_start_is_named(tmp_path):
    plan = make_plan("paper_observers", tmp_path / "bad", duration_s=1.0,
                     node_overrides={"observer": {"omega_o": 5000.0}})
    outcome = run(plan, tmp_path / "bad")
    assert outcome.status == 1 and "observer" in outcome.reason


def test_bad_scenarios_are_refused_with_the_file_and_the_problem(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("nodes: {plant: {}, blender: {}}\n")
    with pytest.raises(ScenarioError, match=r"unknown node\(s\) \['blender'\]"):
        load_scenario(path)
    path.write_text("duration_s: -1\nnodes: {plant: {}}\n")
    with pytest.raises(ScenarioError, match="'duration_s' must be a positive number"):
        load_scenario(path)
    path.write_text("nodes: {dryden: {}}\n")
    with pytest.raises(ScenarioError, match="includes 'plant'"):
        load_scenario(path)
    with pytest.raises(ScenarioError, match="built-in: .*paper_fawg_hover"):
        load_scenario("no_such_scenario")


def test_ctrl_c_stops_every_node_and_leaves_a_complete_bag(tmp_path):
    """SIGINT to ``stvtol-sim run`` (process mode): exit 130, no node left, bag complete —
    also when the runner was started with SIGINT ignored, as a non-interactive shell starts a
    background job (``make test &``): the runner installs its own handler."""
    import os
    import signal
    import subprocess
    import sys
    from pathlib import Path

    run_dir = tmp_path / "interrupted"
    sim = Path(sys.executable).with_name("stvtol-sim")
    process = subprocess.Popen(
        [str(sim), "run", "paper_observers", "--duration", "60", "--out", str(run_dir)],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=dict(os.environ),
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline:
        files = list((run_dir / "bag").glob("*.mcap"))
        if files and files[0].stat().st_size > 100_000:
            break
        time.sleep(0.2)
    process.send_signal(signal.SIGINT)
    output, _ = process.communicate(timeout=60)
    assert process.returncode == 130, output[-2000:]
    assert "interrupted (Ctrl-C)" in output
    recorded = payloads(run_dir / "bag")  # the summary section is there: complete MCAP
    assert len(recorded["/stvtol/ground_truth/odom"]) > 10
    assert (run_dir / "bag" / "metadata.yaml").is_file()
    leftovers = subprocess.run(["pgrep", "-f", str(run_dir)], capture_output=True, text=True)
    assert leftovers.stdout.strip() == ""  # no node of this run is still alive


def test_concurrent_runs_give_the_bags_of_runs_one_after_another(tmp_path):
    """Two process graphs at once (``jobs=2``), each in a domain of its own, record what the
    same plans record one at a time: no cross-talk, and load does not change lockstep."""
    from stvtol_bringup.experiments import EXPERIMENTS, run_experiments

    experiment = EXPERIMENTS["paper_observers"]
    bags = {}
    for mode, composed, jobs in (("sequential", True, 1), ("concurrent", False, 2)):
        started = []

        def execute(plan, run_dir, composed=composed, started=started, **slot):
            started.append(slot.get("domain_id"))
            return run(plan, run_dir, composed=composed, executor_kind="events", **slot)

        runs, report = run_experiments([experiment], tmp_path / mode, execute, seeds=[2],
                                       duration_s=1.0, report=False,
                                       jobs=jobs)[experiment.name]
        assert [r.outcome.ok for r in runs] == [True] * 3, [r.outcome.reason for r in runs]
        assert report is None
        if jobs > 1:  # each run in a reserved domain; two runs at a time used two domains
            assert None not in started and len(set(started)) == 2
        bags[mode] = {r.configuration.label: payloads(r.bag, canonical=True) for r in runs}
    for label, sequential in bags["sequential"].items():
        concurrent = bags["concurrent"][label]
        assert set(sequential) == set(concurrent)
        assert len(concurrent["/stvtol/ground_truth/odom"]) == 200  # none lost, none foreign
        for topic, messages in sequential.items():
            if topic in ("/stvtol/mocap/status", "/stvtol/controller/status"):
                continue  # arrival-order diagnostics (see test_process_mode_equals_composed_mode)
            assert messages == concurrent[topic], f"{label}: {topic} differs"


def test_ctrl_c_stops_concurrent_runs_and_starts_no_more(tmp_path):
    """SIGINT to ``stvtol-sim experiment --jobs 2``: both running graphs stop with complete
    bags, the third configuration never starts, exit 130, no node left."""
    import os
    import signal
    import subprocess
    import sys
    from pathlib import Path

    root = tmp_path / "bags"
    sim = Path(sys.executable).with_name("stvtol-sim")
    process = subprocess.Popen(
        [str(sim), "experiment", "paper_observers", "--seeds", "1", "--duration", "60",
         "--jobs", "2", "--executor", "events", "--no-figures", "--root", str(root)],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=dict(os.environ),
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))  # as `make test &`
    bag_dirs = [root / "paper_observers" / f"ssmc_{observer}_seed1" / "bag"
                for observer in ("scfo", "lesof")]
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        sizes = [sum(f.stat().st_size for f in bag.glob("*.mcap")) for bag in bag_dirs
                 if bag.is_dir()]
        if len(sizes) == 2 and min(sizes) > 100_000:
            break
        time.sleep(0.2)
    process.send_signal(signal.SIGINT)
    output, _ = process.communicate(timeout=90)
    assert process.returncode == 130, output[-3000:]
    for label in ("SCFO", "LESOF"):
        assert f"error: {label} seed 1: interrupted (Ctrl-C)" in output, output[-3000:]
    assert "[paper_observers] LESO seed 1" not in output  # never started
    assert "Publisher already registered" not in output  # one runner node name per row
    for bag in bag_dirs:
        recorded = payloads(bag)  # complete MCAP, summary included
        assert len(recorded["/stvtol/ground_truth/odom"]) > 10
        assert (bag / "metadata.yaml").is_file()
    leftovers = subprocess.run(["pgrep", "-f", str(root)], capture_output=True, text=True)
    assert leftovers.stdout.strip() == ""


def test_a_real_time_run_favours_the_world_and_the_flight_stack(tmp_path, monkeypatch):
    import os
    from dataclasses import replace

    from stvtol_bringup import launch
    from stvtol_bringup.scenario import load_scenario, plan_run

    scenario = replace(load_scenario("paper_fawg_hover"), duration_s=3.0)
    plan = plan_run(scenario, tmp_path, realtime=True, output=tmp_path / "rt" / "bag")
    plan.parameters["recorder"]["output"] = str(plan.output)
    seen: dict[str, object] = {}
    original = launch.ProcessGraph.start

    def start(self):
        original(self)
        seen["scheduling"] = self.scheduling
        for name, process in self.processes.items():
            seen[name] = (os.getpriority(os.PRIO_PROCESS, process.pid),
                          os.sched_getaffinity(process.pid))

    monkeypatch.setattr(launch.ProcessGraph, "start", start)
    outcome = run(plan, tmp_path / "rt", composed=False, executor_kind="events")
    assert outcome.ok, outcome.reason
    assert set(seen) == {"scheduling", "recorder", "setpoint", "flight_stack", "mocap_emulator",
                         "fawg", "plant"}  # the bridge, observer and controller: one process
    cpus = sorted(os.sched_getaffinity(0))
    if launch.realtime_scheduling_refused() is None:
        assert "nice −20" in seen["scheduling"]
        assert {seen[name][0] for name in ("plant", "mocap_emulator", "flight_stack")} == {-20}
        assert seen["fawg"][0] == seen["setpoint"][0] == -10
        assert seen["recorder"][0] == 0  # only what the experiment times is favoured
        if len(cpus) >= 2:  # the capture chain on the last core, the rest of the world not
            assert seen["mocap_emulator"][1] == seen["flight_stack"][1] == {cpus[-1]}
            assert cpus[-1] not in seen["plant"][1]
    else:  # the machine refuses it: every process ordinary, and the run says why
        assert "refused" in seen["scheduling"]
        assert all(seen[name][0] == 0 for name in seen if name != "scheduling")
    recorded = payloads(tmp_path / "rt" / "bag")
    assert len(recorded["/stvtol/actuators/command"]) > 300  # the flight stack flew it
