"""How a real-time run favours the world and the flight stack (stvtol_bringup.scheduling)."""

from __future__ import annotations

from stvtol_bringup import launch, scheduling
from stvtol_bringup.scenario import load_scenario, plan_run


def test_the_capture_chain_gets_the_last_core_and_every_other_process_the_others(
        monkeypatch):
    monkeypatch.setattr(scheduling.os, "sched_getaffinity", lambda pid: {0, 1, 2})
    assert scheduling.realtime_cpus("flight_stack") == {2}
    assert scheduling.realtime_cpus("mocap_emulator") == {2}
    assert scheduling.realtime_cpus("plant") == scheduling.realtime_cpus("fawg") == {0, 1}
    # The run's own other work (not favoured) stays off the chain's core too.
    assert scheduling.realtime_cpus("recorder") == scheduling.realtime_cpus("foxglove") == {0, 1}
    monkeypatch.setattr(scheduling.os, "sched_getaffinity", lambda pid: {0})
    assert scheduling.realtime_cpus("flight_stack") is None  # one core: nothing to pin


def test_a_machine_that_refuses_it_runs_in_real_time_with_ordinary_scheduling_and_says_why(
        tmp_path, monkeypatch):
    monkeypatch.setattr(launch, "realtime_scheduling_refused",
                        lambda: "PermissionError: [Errno 13] Permission denied")
    plan = plan_run(load_scenario("paper_fawg_hover"), tmp_path, realtime=True)
    graph = launch.ProcessGraph(plan, {}, tmp_path / "logs")
    assert graph.nice == {}
    assert graph.scheduling == ("real time: ordinary scheduling (nice −20 refused here: "
                                "PermissionError: [Errno 13] Permission denied); other work "
                                "on the machine delays the run")
    monkeypatch.setattr(launch, "realtime_scheduling_refused", lambda: None)
    assert launch.ProcessGraph(plan, {}, tmp_path / "logs").nice == scheduling.REALTIME_NICE
    lockstep = plan_run(load_scenario("paper_fawg_hover"), tmp_path)
    graph = launch.ProcessGraph(lockstep, {}, tmp_path / "logs")
    assert graph.nice == {} and graph.scheduling == "lockstep: ordinary scheduling"


def test_the_check_answers_on_this_machine():
    refused = scheduling.realtime_scheduling_refused()
    assert refused is None or (isinstance(refused, str) and refused)
