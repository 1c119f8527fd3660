"""run_node: a bad STVTOL_EXECUTOR value is refused with the reason and status 1."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest


@pytest.mark.ros
def test_unknown_executor_is_refused_with_the_reason(ros_domain):
    setpoint = Path(sys.executable).parent / "setpoint"  # any node's console script
    environment = {**os.environ, "STVTOL_EXECUTOR": "multi",
                   "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    result = subprocess.run([str(setpoint), "--ros-args", "-p", "lockstep:=false"],
                            env=environment, capture_output=True, text=True, timeout=60)
    assert result.returncode == 1
    assert ("error: setpoint: STVTOL_EXECUTOR='multi': expected 'single' or 'events'"
            in result.stderr)
