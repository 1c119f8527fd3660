"""player: schedule arithmetic, selection/remapping, and playback over real DDS."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
from bringup_helpers import pose_stamped, serialize, spin_until, stamp, write_bag
from geometry_msgs.msg import PoseStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String

from stvtol_bringup.playback import BagOpenError, BagSource, bag_time_at, due_offset_ns
from stvtol_bringup.player import Player
from stvtol_common.params import ParameterError
from stvtol_common.qos import latched_qos, lockstep_qos
from stvtol_common.timing import stamp_to_nanoseconds

T0 = 5_000_000_000  # bag log times start at 5 s
STEP = 200_000_000  # one setpoint every 0.2 s
COUNT = 6


def flight_bag(directory: Path) -> tuple[Path, list[bytes]]:
    """Setpoints at T0 + k·0.2 s (x = k), a recorded /clock (at 12345 s) and the run info."""
    setpoints = [pose_stamped(k * STEP, float(k)) for k in range(COUNT)]
    messages = [("/stvtol/run/info", "std_msgs/msg/String", T0,
                 serialize("std_msgs/msg/String", data="scenario: replay"))]
    for k in range(COUNT):
        messages.append(("/stvtol/setpoint", "geometry_msgs/msg/PoseStamped", T0 + k * STEP,
                         setpoints[k]))
        messages.append(("/clock", "rosgraph_msgs/msg/Clock", T0 + k * STEP + 1,
                         serialize("rosgraph_msgs/msg/Clock", clock=stamp(12_345_000_000_000))))
    return write_bag(directory, messages, latched=["/stvtol/run/info"]), setpoints


def test_schedule_arithmetic():
    assert due_offset_ns(T0 + 1_000_000_000, T0, 2.0) == 500_000_000
    assert due_offset_ns(T0 + 300, T0, 0.5) == 600
    assert bag_time_at(500_000_000, T0, 2.0) == T0 + 1_000_000_000


def test_source_selection_remapping_and_offset(tmp_path):
    bag, setpoints = flight_bag(tmp_path / "bag")
    source = BagSource(bag, ["/stvtol/setpoint"], {"/stvtol/setpoint": "/replay/setpoint"})
    assert list(source.topics) == ["/stvtol/setpoint"]
    items = list(source.items(start_offset_s=0.5))
    assert [i.bag_time_ns for i in items] == [T0 + k * STEP for k in range(3, COUNT)]
    assert {i.topic for i in items} == {"/replay/setpoint"}
    # The bag's span is that of its messages (the last one is a /clock at +1 ns).
    assert (source.first_ns, source.last_ns) == (T0, T0 + (COUNT - 1) * STEP + 1)
    assert [i.data for i in items] == setpoints[3:]
    everything = BagSource(bag, exclude=["/clock"])
    assert set(everything.topics) == {"/stvtol/setpoint", "/stvtol/run/info"}
    assert everything.topics["/stvtol/run/info"].transient_local
    with pytest.raises(BagOpenError, match="no recorded topic matches"):
        BagSource(bag, ["/nothing"])
    with pytest.raises(BagOpenError, match="no such bag"):
        BagSource(tmp_path / "absent")
    (tmp_path / "half").mkdir()
    with pytest.raises(BagOpenError, match="stvtol-bag repair"):
        BagSource(tmp_path / "half")


def make_player(context: object, bag: Path, **params: object) -> Player:
    overrides = [Parameter("bag", value=str(bag)), Parameter("exit_on_end", value=False),
                 Parameter("start_delay_s", value=0.0), Parameter("wait_for_subscribers", value=1)]
    overrides += [Parameter(name, value=value) for name, value in params.items()]
    return Player(context=context, parameter_overrides=overrides)


@pytest.mark.ros
def test_playback_timing_rate_and_remapping(ros_context, tmp_path):
    bag, setpoints = flight_bag(tmp_path / "bag")
    player = make_player(ros_context, bag, rate=2.0, topics=["/stvtol/setpoint"],
                         remappings=["/stvtol/setpoint:=/replay/setpoint"])
    listener = Node("listener", context=ros_context)
    arrivals: list[tuple[int, bytes]] = []
    originals: list[bytes] = []
    listener.create_subscription(PoseStamped, "/replay/setpoint",
                                 lambda raw: arrivals.append((time.monotonic_ns(), raw)),
                                 lockstep_qos(), raw=True)
    listener.create_subscription(PoseStamped, "/stvtol/setpoint",
                                 lambda raw: originals.append(raw), lockstep_qos(), raw=True)
    listener.create_subscription(String, "/stvtol/run/info", lambda raw: originals.append(raw),
                                 latched_qos(), raw=True)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(player)
    executor.add_node(listener)
    assert spin_until(executor, lambda: player.done, timeout_s=8.0)
    assert spin_until(executor, lambda: len(arrivals) == COUNT)
    # The recorded CDR bytes arrive unchanged, on the remapped topic only.
    assert [raw for _, raw in arrivals] == setpoints
    assert originals == []
    # Original spacing 0.2 s at rate 2 → 0.1 s (rate 1 would give 0.2 s). Tolerances: median
    # gap ±20 ms, each gap ±60 ms, span ±0.1 s — a 1 ms scheduler poll plus executor turns on a
    # shared 2-core machine; the exact arithmetic is tested above.
    gaps = [(b - a) / 1e9 for (a, _), (b, _) in zip(arrivals, arrivals[1:], strict=False)]
    assert abs(float(np.median(gaps)) - 0.1) < 0.02, gaps
    assert all(abs(gap - 0.1) < 0.06 for gap in gaps), gaps
    total = (arrivals[-1][0] - arrivals[0][0]) / 1e9
    assert abs(total - 0.5) < 0.1, total
    for node in (player, listener):
        node.destroy_node()


@pytest.mark.ros
def test_loop_and_generated_clock(ros_context, tmp_path):
    bag, _ = flight_bag(tmp_path / "bag")
    # start_delay_s: let all three of the listener's subscriptions match before the first
    # message (wait_for_subscribers only sees one), so nothing of loop 1 is lost.
    player = make_player(ros_context, bag, rate=4.0, loop=True, publish_clock=True,
                         clock_rate_hz=200.0, start_delay_s=0.5)
    listener = Node("listener", context=ros_context)
    setpoints: list[float] = []
    clocks: list[int] = []
    infos: list[str] = []
    listener.create_subscription(PoseStamped, "/stvtol/setpoint",
                                 lambda m: setpoints.append(m.pose.position.x), lockstep_qos())
    listener.create_subscription(Clock, "/clock",
                                 lambda m: clocks.append(stamp_to_nanoseconds(m.clock)),
                                 lockstep_qos())
    listener.create_subscription(String, "/stvtol/run/info", lambda m: infos.append(m.data),
                                 latched_qos())
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(player)
    executor.add_node(listener)
    assert spin_until(executor, lambda: len(setpoints) >= 2 * COUNT + 1, timeout_s=8.0)
    assert player.loops >= 2 and not player.done
    assert setpoints[: 2 * COUNT] == [float(k) for k in range(COUNT)] * 2
    assert infos and infos[0] == "scenario: replay"
    # Generated /clock carries bag time; the recorded /clock (12345 s) is not replayed.
    assert clocks and all(T0 <= c <= T0 + (COUNT - 1) * STEP + 1 for c in clocks)
    # Within a loop the generated clock only moves forward; it steps back once per restart.
    backward_steps = sum(1 for a, b in zip(clocks, clocks[1:], strict=False) if b < a)
    assert 1 <= backward_steps <= player.loops
    for node in (player, listener):
        node.destroy_node()


@pytest.mark.ros
def test_bad_player_parameters(ros_context, tmp_path):
    with pytest.raises(ParameterError, match="'bag'.*no such bag directory"):
        make_player(ros_context, tmp_path / "absent")
    bag, _ = flight_bag(tmp_path / "bag")
    with pytest.raises(ParameterError, match="remappings.*'/a-/b'"):
        make_player(ros_context, bag, remappings=["/a-/b"])
    with pytest.raises(ParameterError, match="'bag' = ''"):
        Player(context=ros_context)


def test_player_config_file_matches_the_parameters():
    import yaml

    from stvtol_bringup.player import SPECS

    config = yaml.safe_load((Path(__file__).parents[1] / "config" / "player.yaml").read_text())
    assert config["player"]["ros__parameters"] == {spec.name: spec.default for spec in SPECS}


@pytest.mark.ros
def test_player_console_script_plays_and_exits(ros_context, tmp_path):
    import os
    import subprocess
    import sys

    bag, setpoints = flight_bag(tmp_path / "bag")
    listener = Node("listener", context=ros_context)
    received: list[bytes] = []
    listener.create_subscription(PoseStamped, "/stvtol/setpoint", received.append,
                                 lockstep_qos(), raw=True)
    config = Path(__file__).parents[1] / "config" / "player.yaml"
    process = subprocess.Popen(
        [str(Path(sys.executable).parent / "player"), "--ros-args", "--params-file",
         str(config), "-p", f"bag:={bag}", "-p", "rate:=5.0", "-p", "wait_for_subscribers:=1",
         "-p", "topics:=['/stvtol/setpoint']"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=dict(os.environ))
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(listener)
    try:
        assert spin_until(executor, lambda: process.poll() is not None and
                          len(received) == COUNT, timeout_s=15.0)
    finally:
        if process.poll() is None:
            process.kill()
        stdout, stderr = process.communicate(timeout=10)
    listener.destroy_node()
    assert process.returncode == 0, stderr
    assert f"published {COUNT} messages" in stdout
    assert received == setpoints
