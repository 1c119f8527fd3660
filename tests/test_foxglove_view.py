"""The live Foxglove view of a running graph (issue 19, part 2), over real DDS and WebSocket.

One lockstep run of ``paper_fawg_hover`` is made twice with the same seed, the second with the
view (``execute(…, foxglove_port=0)``, as ``stvtol-sim run --foxglove 0``) and a Foxglove
WebSocket client subscribed to it: the client decodes the odometry and the actuator command from
the raw CDR with rosbags, and both bags hold the same payloads.
"""

from __future__ import annotations

import json
import re
import struct
import threading
import time
from pathlib import Path
from typing import Any

import pytest
from graph_helpers import TYPESTORE, make_plan, payloads, run
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import ClientConnection, connect

from stvtol_bringup.msgdefs import MessageDefinitions
from stvtol_bringup.sim_cli import main as sim_main

pytestmark = pytest.mark.ros

#: The Foxglove WebSocket protocol (the ws-protocol "foxglove.websocket.v1" messages) under the
#: name every foxglove-sdk server negotiates; it refuses the old name (HTTP 400).
SUBPROTOCOL = "foxglove.sdk.v1"
WANTED = ("/stvtol/odom", "/stvtol/actuators/command", "/stvtol/ground_truth/odom",
          "/foxglove/scene", "/foxglove/flight")
DURATION_S = 0.5
SEED = 2


def _port_from_log(log: Path, timeout_s: float = 30.0) -> int:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if log.is_file() and (match := re.search(r"serving ws://127\.0\.0\.1:(\d+)",
                                                 log.read_text(errors="replace"))):
            return int(match.group(1))
        time.sleep(0.05)
    raise AssertionError(f"the view never served (log {log})")


class Client:
    """A minimal Foxglove WebSocket client: channels by topic, messages by topic."""

    def __init__(self, ws: ClientConnection) -> None:
        assert ws.subprotocol == SUBPROTOCOL
        self.ws = ws
        self.server_info: dict[str, Any] | None = None
        self.channels: dict[str, dict[str, Any]] = {}
        self.subscribed: dict[int, str] = {}
        self.messages: dict[str, list[tuple[int, bytes]]] = {}

    def pump(self, timeout_s: float) -> None:
        """Handle what arrives within ``timeout_s``; subscribe to wanted topics on advertise."""
        try:
            frame = self.ws.recv(timeout=timeout_s)
        except TimeoutError:
            return
        if isinstance(frame, str):
            message = json.loads(frame)
            if message["op"] == "serverInfo":
                self.server_info = message
            elif message["op"] == "advertise":
                fresh = []
                for channel in message["channels"]:
                    self.channels[channel["topic"]] = channel
                    if channel["topic"] in WANTED:
                        fresh.append(channel)
                subscriptions = []
                for channel in fresh:
                    subscription = len(self.subscribed) + 1
                    self.subscribed[subscription] = channel["topic"]
                    subscriptions.append({"id": subscription, "channelId": channel["id"]})
                if subscriptions:
                    self.ws.send(json.dumps({"op": "subscribe",
                                             "subscriptions": subscriptions}))
            return
        assert frame[0] == 0x01, f"unexpected binary opcode {frame[0]}"
        subscription, received = struct.unpack_from("<IQ", frame, 1)
        topic = self.subscribed[subscription]
        self.messages.setdefault(topic, []).append((received, bytes(frame[13:])))


def test_the_view_serves_decodable_topics_and_leaves_the_recorded_payloads_alone(tmp_path):
    plain = make_plan("paper_fawg_hover", tmp_path / "plain", duration_s=DURATION_S, seed=SEED)
    outcome = run(plain, tmp_path / "plain")
    assert outcome.ok, outcome.reason

    viewed = make_plan("paper_fawg_hover", tmp_path / "viewed", duration_s=DURATION_S, seed=SEED)
    result: dict[str, Any] = {}
    thread = threading.Thread(target=lambda: result.update(
        outcome=run(viewed, tmp_path / "viewed", foxglove_port=0)))
    thread.start()
    client = None
    try:
        port = _port_from_log(tmp_path / "viewed" / "logs" / "foxglove.log")
        with connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL],
                     open_timeout=10) as ws:
            client = Client(ws)
            while thread.is_alive():
                client.pump(0.1)
            end = time.monotonic() + 0.5  # what the server still has queued
            while time.monotonic() < end:
                client.pump(0.1)
    except ConnectionClosed:
        pass  # the view stops with the run
    finally:
        thread.join(timeout=120)
    assert client is not None
    assert result["outcome"].ok, result["outcome"].reason
    assert client.server_info is not None and client.server_info["name"] == "stvtol"

    # Every graph topic is a raw CDR channel with its ROS 2 definition as schema.
    definitions = MessageDefinitions()
    for topic in ("/stvtol/odom", "/stvtol/actuators/command", "/stvtol/imu", "/clock",
                  "/wind/fawg/velocity", "/stvtol/observer/disturbance", "/stvtol/run/info"):
        channel = client.channels[topic]
        assert (channel["encoding"], channel["schemaEncoding"]) == ("cdr", "ros2msg"), topic
        assert channel["schema"] == definitions.get(channel["schemaName"]).text, topic
    assert client.channels["/foxglove/scene"]["schemaName"] == "foxglove.SceneUpdate"

    odometry = [TYPESTORE.deserialize_cdr(data, "nav_msgs/msg/Odometry")
                for _, data in client.messages.get("/stvtol/odom", [])]
    commands = [TYPESTORE.deserialize_cdr(data, "sensor_msgs/msg/JointState")
                for _, data in client.messages.get("/stvtol/actuators/command", [])]
    assert odometry and commands, {t: len(m) for t, m in client.messages.items()}
    assert odometry[-1].header.frame_id == "map_ned"
    assert abs(odometry[-1].pose.pose.position.z - (-1.0)) < 0.1  # hovering 1 m up
    assert len(commands[-1].name) == len(commands[-1].position) > 0
    assert client.messages.get("/foxglove/scene")
    flight = [json.loads(data) for _, data in client.messages.get("/foxglove/flight", [])]
    assert flight and 60.0 < flight[-1]["pitch_deg"] < 120.0  # a tail-sitter hovers nose up

    # The view did not change the run.
    first, second = payloads(tmp_path / "plain" / "bag"), payloads(tmp_path / "viewed" / "bag")
    assert set(first) == set(second)
    assert len(first["/stvtol/ground_truth/odom"]) == round(DURATION_S * 200)
    for topic in first:
        assert first[topic] == second[topic], f"{topic} differs with the view on"

    # What the client got is what the recorder got (up to Fast DDS's trailing alignment bytes).
    recorded = set(payloads(tmp_path / "viewed" / "bag", canonical=True)[
        "/stvtol/actuators/command"])
    for _, data in client.messages["/stvtol/actuators/command"]:
        canonical = bytes(TYPESTORE.serialize_cdr(TYPESTORE.deserialize_cdr(
            data, "sensor_msgs/msg/JointState"), "sensor_msgs/msg/JointState"))
        assert canonical in recorded


def test_a_bad_port_is_refused_before_anything_runs(tmp_path, capsys):
    status = sim_main(["run", "paper_fawg_hover", "--foxglove", "70000",
                       "--out", str(tmp_path / "run")])
    assert status == 1
    assert capsys.readouterr().err.strip() == "error: foxglove: port 70000 is not in 0..65535"
    assert not (tmp_path / "run").exists()
