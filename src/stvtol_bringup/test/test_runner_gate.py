"""The runner's start gate refuses a graph whose endpoints can never match (QoS)."""

from __future__ import annotations

import pytest
from bringup_helpers import spin_until
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from stvtol_bringup.runner_node import RunnerNode
from stvtol_common.node import StvtolNode


@pytest.mark.ros
def test_incompatible_qos_pair_is_named(ros_context):
    talker = StvtolNode("talker", context=ros_context)
    listener = StvtolNode("listener", context=ros_context)
    runner = RunnerNode({}, {}, duration_s=1.0, show_progress=False, context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (talker, listener, runner):
        executor.add_node(node)
    try:
        talker.create_publisher(String, "/gate/ok", 10)
        listener.create_subscription(String, "/gate/ok", lambda m: None, 10)
        assert spin_until(executor, lambda: runner.count_subscribers("/gate/ok") == 1)
        assert runner.incompatible() == []
        best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
        talker.create_publisher(String, "/gate/bad", best_effort)
        listener.create_subscription(String, "/gate/bad", lambda m: None, 10)  # reliable
        assert spin_until(executor, lambda: bool(runner.incompatible()))
        (problem,) = runner.incompatible()
        assert problem.startswith("/gate/bad: 'listener' cannot receive from 'talker'")
        assert "Best effort publisher and reliable subscription" in problem
    finally:
        runner.close()
        for node in (talker, listener, runner):
            node.destroy_node()


def test_every_node_is_told_how_many_readers_each_planned_topic_has(tmp_path):
    # What a first sample waits for (StvtolNode, expected_readers): the plan's subscribers.
    from stvtol_bringup.scenario import load_scenario, plan_run

    plan = plan_run(load_scenario("paper_fawg_hover"), tmp_path, "ssmc", "scfo", 1)
    readers = dict(entry.rsplit(":", 1) for entry in plan.parameters["controller"]
                   ["expected_readers"])
    # The observer takes the command inside the flight stack's process: only the plant's DDS
    # reader counts; the odometry goes only to the recorder over DDS (found later).
    assert readers["/stvtol/actuators/command"] == "1"
    assert readers["/stvtol/ground_truth/odom"] == "3"  # mocap emulator, fawg, recorder
    assert "/stvtol/odom" not in readers
    assert "/stvtol/controller/reference" not in readers  # only the recorder, found later
    assert all(params["expected_readers"] == plan.parameters["controller"]["expected_readers"]
               for params in plan.parameters.values())
    # The plant checks its own outputs before tick 0 from the same counts.
    assert plan.parameters["plant"]["wait_for_subscribers"] == [
        "/clock:4", "/stvtol/ground_truth/odom:3", "/stvtol/imu:2",
        "/stvtol/ground_truth/disturbance:1"]  # /clock: recorder, fawg, bridge, setpoint;
    # the IMU: recorder and the flight stack (one DDS subscription for observer and controller)


def test_the_flight_stack_subscribes_over_dds_only_to_what_it_does_not_publish(tmp_path):
    from stvtol_bringup.graph import expected_subscriptions
    from stvtol_bringup.scenario import load_scenario, plan_run

    plan = plan_run(load_scenario("paper_fawg_hover"), tmp_path, "ssmc", "scfo", 1)
    pairs = expected_subscriptions(plan.parameters)
    members = {"bridge", "observer", "controller"}
    flight_stack = sorted((topic, node) for topic, node in pairs if node in members)
    assert flight_stack == [
        ("/clock", "bridge"), ("/mocap/stvtol/pose", "bridge"),
        ("/stvtol/imu", "controller"),  # the first member (registry order) takes it for both
        ("/stvtol/setpoint", "controller")]
    # Outside the flight stack nothing changes: each node its own subscriptions.
    assert ("/stvtol/actuators/command", "plant") in pairs
    assert ("/stvtol/imu", "recorder") in pairs


def test_jobs_below_one_are_refused_with_the_reason(capsys):
    # Bad input to the concurrent runner: a clear error, nothing started.
    from stvtol_bringup import demo, sim_cli
    from stvtol_bringup.experiments import run_plans

    with pytest.raises(ValueError, match="jobs must be at least 1, got 0"):
        run_plans([], lambda plan, run_dir: None, jobs=0)
    assert sim_cli.main(["experiment", "paper_observers", "--jobs", "0"]) == 1
    assert "error: --jobs must be at least 1, got 0" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_info:
        demo.main(["--jobs", "-1"])
    assert exit_info.value.code == 2
    assert "--jobs must be at least 1, got -1" in capsys.readouterr().err
