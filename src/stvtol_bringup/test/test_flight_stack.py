"""The flight_stack executable: the bridge, observer and controller as one process."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

FLIGHT_STACK = str(Path(sys.executable).with_name("flight_stack"))


@pytest.mark.ros
def test_an_unknown_member_is_refused_naming_it():
    result = subprocess.run([FLIGHT_STACK, "observer", "blender", "--ros-args"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 1
    assert "error: flight_stack: not flight-stack nodes: ['blender']" in result.stderr
    assert "Traceback" not in result.stderr


@pytest.mark.ros
def test_a_member_that_cannot_start_ends_the_process_naming_the_node(tmp_path):
    params = tmp_path / "observer.yaml"
    params.write_text("observer:\n  ros__parameters:\n    omega_o: 5000.0\n")
    result = subprocess.run([FLIGHT_STACK, "--ros-args", "--params-file", str(params)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 1
    assert "error: flight_stack: observer" in result.stderr and "omega_o" in result.stderr
    assert "Traceback" not in result.stderr
