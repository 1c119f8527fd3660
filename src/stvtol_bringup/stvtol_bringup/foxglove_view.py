"""The live view beside a run: the ``foxglove`` node in a process of its own (``stvtol-sim run
--foxglove``), started as ``ros2 run stvtol_bringup foxglove`` would start it.

No rclpy and no foxglove-sdk import here, so ``stvtol-sim`` starts without them when the view is
not asked for.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import time
from pathlib import Path


class FoxgloveError(RuntimeError):
    """The live view could not be started; the message starts with ``foxglove:``."""


#: The node's start-up line, which names the port it serves.
_SERVING = re.compile(r"serving ws://127\.0\.0\.1:(\d+)")
#: Longest wait [s, wall] for the view process to serve, and for it to exit after SIGTERM.
VIEW_START_TIMEOUT_S = 30.0
VIEW_STOP_TIMEOUT_S = 5.0


class ViewProcess:
    """The ``foxglove`` node as a process of its own beside a run (``stvtol-sim run
    --foxglove``), started as ``ros2 run stvtol_bringup foxglove`` would start it."""

    def __init__(self, port: int, log_dir: Path, domain_id: int | None = None,
                 timeout_s: float = VIEW_START_TIMEOUT_S) -> None:
        """Start the node serving ``port`` (0 = any free one) and wait until it serves
        (``self.port``); raises FoxgloveError (the node's own error line) if it cannot."""
        from stvtol_bringup.launch import _terminate_with_parent, resolve_executable

        if not 0 <= port <= 65535:
            raise FoxgloveError(f"foxglove: port {port} is not in 0..65535")
        log_dir.mkdir(parents=True, exist_ok=True)
        self.log_path = log_dir / "foxglove.log"
        environment = dict(os.environ)
        environment.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        environment["PYTHONUNBUFFERED"] = "1"
        if domain_id is not None:
            environment["ROS_DOMAIN_ID"] = str(domain_id)
        command = [resolve_executable("stvtol_bringup", "foxglove"), "--ros-args",
                   "-p", f"port:={port}"]
        with self.log_path.open("wb") as log:
            self.process = subprocess.Popen(
                command, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                env=environment, start_new_session=True, preexec_fn=_terminate_with_parent)
        self.port = self._wait_serving(timeout_s)

    def _log_text(self) -> str:
        try:
            return self.log_path.read_text(errors="replace")
        except OSError:
            return ""

    def _wait_serving(self, timeout_s: float) -> int:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if match := _SERVING.search(self._log_text()):
                return int(match.group(1))
            if self.process.poll() is not None:
                lines = [line for line in self._log_text().splitlines() if line.strip()]
                errors = [line.removeprefix("error: ") for line in lines
                          if line.startswith("error:")]
                reason = (errors or lines or [f"exited with status {self.process.returncode}"])
                raise FoxgloveError(reason[-1] if reason[-1].startswith("foxglove:")
                                    else f"foxglove: {reason[-1]}")
            time.sleep(0.05)
        self.stop()
        raise FoxgloveError(f"foxglove: the view did not serve within {timeout_s:g} s "
                            f"(see {self.log_path})")

    def stop(self) -> None:
        """SIGTERM, then SIGKILL after VIEW_STOP_TIMEOUT_S (idempotent)."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=VIEW_STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
