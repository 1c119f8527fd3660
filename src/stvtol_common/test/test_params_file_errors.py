"""A node given a --params-file it cannot use ends with 'error: <node>: …', status 1, no traceback.

rcl parses the params file inside ``rclpy.init``; ``stvtol_common.entry.run_node`` reports what it
refuses (docs/faults.md, "Malformed parameters").
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

MALFORMED = "setpoint:\n  ros__parameters:\n    kind: [hover\n    position: [0.0, 0.0, -1.0]\n"


def _run_setpoint(arguments: list[str]) -> subprocess.CompletedProcess:
    setpoint = Path(sys.executable).with_name("setpoint")  # any node's console script
    assert setpoint.exists(), "console script missing: run make setup"
    environment = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    return subprocess.run([str(setpoint), "--ros-args", *arguments], env=environment,
                          capture_output=True, text=True, timeout=30)


@pytest.mark.ros
@pytest.mark.parametrize("problem", ["malformed", "missing", "wrong type"])
def test_unusable_params_file_ends_the_node_with_error_and_status_1(problem, tmp_path,
                                                                     ros_domain):
    params = tmp_path / "setpoint.yaml"
    if problem == "malformed":
        params.write_text(MALFORMED)
    elif problem == "wrong type":
        params.write_text("setpoint:\n  ros__parameters:\n    sine_period_s: ten\n")
    start = time.monotonic()
    result = _run_setpoint(["--params-file", str(params)])
    assert time.monotonic() - start < 10.0
    assert result.returncode == 1, result.stderr
    assert "Traceback" not in result.stderr + result.stdout
    error_lines = [line for line in result.stderr.splitlines() if line.startswith("error:")]
    assert len(error_lines) == 1, result.stderr
    line = error_lines[0]
    assert line.startswith("error: setpoint: "), line
    if problem == "wrong type":
        assert "sine_period_s" in line and "DOUBLE" in line, line
    else:
        assert "params file" in line and str(params) in line, line
        assert ".c:" not in line, line  # rcl's C source locations are stripped
        if problem == "malformed":
            assert "line 3" in line, line  # where the YAML breaks
