"""Shipped parameter files are valid for the nodes; executables fail cleanly on bad parameters."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from rclpy.parameter import Parameter

from stvtol_mocap_bridge.bridge_node import MocapBridgeNode
from stvtol_mocap_bridge.emulator_node import MocapEmulatorNode

pytestmark = pytest.mark.ros

CONFIG = Path(__file__).resolve().parents[1] / "config"
NODES = {"bridge": MocapBridgeNode, "mocap_emulator": MocapEmulatorNode}


@pytest.mark.parametrize("file_name", ["bridge.yaml", "mocap_emulator.yaml", "mocap_faults.yaml"])
def test_config_files_declare_cleanly(ros_context, file_name):
    document = yaml.safe_load((CONFIG / file_name).read_text())
    assert document, file_name
    for node_name, section in document.items():
        values = section["ros__parameters"]
        node = NODES[node_name](context=ros_context, parameter_overrides=[
            Parameter(name, value=value) for name, value in values.items()])
        try:
            for name, value in values.items():
                assert node.get_parameter(name).value == value, (file_name, name)
        finally:
            node.destroy_node()


def test_emulator_faults_config_schedules_its_faults(ros_context):
    values = yaml.safe_load((CONFIG / "mocap_faults.yaml").read_text())["mocap_emulator"][
        "ros__parameters"]
    node = MocapEmulatorNode(context=ros_context, parameter_overrides=[
        Parameter(name, value=value) for name, value in values.items()])
    try:
        config = node.emulator.config
        assert config.dropout_windows_s == ((5.0, 5.5),)
        assert config.outlier_times_s == (2.0, 8.0)
        assert (config.rate_divisor, config.latency_ticks) == (2, 2)
    finally:
        node.destroy_node()


@pytest.mark.parametrize(
    ("executable_name", "arguments", "named"),
    [
        ("bridge", ["-p", "mocap_frame:=zup"], "mocap_frame"),
        ("bridge", ["--params-file", str(CONFIG / "bridge.yaml"), "-p", "max_speed_mps:=-2.0"],
         "max_speed_mps"),
        ("mocap_emulator", ["--params-file", str(CONFIG / "mocap_faults.yaml"),
                            "-p", "dropout_windows_s:=[1.0]"], "dropout_windows_s"),
    ],
)
def test_executable_exits_1_naming_the_bad_parameter(executable_name, arguments, named):
    # The shipped params files parse; the override is refused with 'error: …' and status 1.
    executable = Path(sys.executable).with_name(executable_name)
    assert executable.exists(), "console script missing: reinstall the package editable"
    result = subprocess.run(
        [str(executable), "--ros-args", *arguments], capture_output=True, text=True,
        timeout=60, env={**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"})
    assert result.returncode == 1, result.stderr
    assert "error:" in result.stderr and named in result.stderr
