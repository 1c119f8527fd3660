"""Start a planned run's nodes and supervise it (docs/design.md §1, §4).

Two ways, same nodes and parameter files:

* :class:`ProcessGraph` — every node its own OS process, started exactly as ``ros2 run`` would
  (``<exe> --ros-args --params-file <node>.yaml``), output to ``<bag>/../logs/<node>.log``;
  the flight stack (bridge, observer, controller) is one process, ``flight_stack``
  (:mod:`stvtol_bringup.flight_stack`), as on a vehicle;
* :class:`ComposedGraph` — every node constructed in this process with the same
  ``--ros-args --params-file`` arguments, all on one executor (SingleThreaded or Events); the
  flight stack's nodes hand their topics over inside it there too.

:func:`supervise` drives either: it holds the run at the start gate (:class:`RunnerNode`),
releases it, shows progress, and ends it when the plant finishes, when any node dies (naming it
and its exit reason), on Ctrl-C, or on a timeout — then stops every remaining node, the
recorder last so that the bag is complete. Nothing keeps running afterwards.
"""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
import threading
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rclpy.executors import ExternalShutdownException

from stvtol_bringup import flight_stack
from stvtol_bringup.graph import (
    FLIGHT_STACK_PROCESS,
    NODES,
    flight_stack_members,
    process_of,
    processes,
)
from stvtol_bringup.runner_node import RunnerNode
from stvtol_bringup.scenario import RunPlan
from stvtol_bringup.scheduling import (
    REALTIME_NICE,
    realtime_cpus,
    realtime_scheduling_refused,
    set_nice,
)
from stvtol_common.entry import EXECUTOR_ENV
from stvtol_common.node import first_run_finished
from stvtol_dynamics.simulator import Outcome

#: How long nodes get to exit after SIGTERM before SIGKILL [s].
STOP_TIMEOUT_S = 15.0
#: Composed mode: wall time to keep spinning after the end, so queued messages are delivered.
COMPOSED_DRAIN_S = 0.5


@dataclass
class RunOutcome:
    """How a run ended: ``status`` 0 = the plant completed its duration."""

    status: int
    reason: str
    wall_time_s: float = 0.0
    real_time_factor: float = 0.0

    @property
    def ok(self) -> bool:
        """True when the run completed."""
        return self.status == 0

    @property
    def interrupted(self) -> bool:
        """True when Ctrl-C (or a stop request) ended the run (status 130)."""
        return self.status == 130

    @property
    def outcome(self) -> Outcome:
        """How the run ended, in words: completed, diverged, hit the wind wall (both from the
        plant's reason), failed (a node, the gate, a timeout) or interrupted."""
        return Outcome.of_reason(self.reason, self.status)


def resolve_executable(package: str, executable: str) -> str:
    """The node executable: beside this Python (console scripts of the venv), else the
    ``ros2 run`` location ``<prefix>/lib/<package>/<executable>`` from the ament index."""
    candidate = Path(sys.executable).with_name(executable)
    if candidate.is_file():
        return str(candidate)
    try:
        from ament_index_python.packages import get_package_prefix

        installed = Path(get_package_prefix(package)) / "lib" / package / executable
        if installed.is_file():
            return str(installed)
    except (ImportError, LookupError, OSError, ValueError):
        pass
    raise FileNotFoundError(f"executable '{executable}' of package '{package}' not found")


def _terminate_with_parent() -> None:
    """In the child before exec: get SIGTERM if the runner dies (even by SIGKILL), so no node
    outlives its run (Linux ``prctl(PR_SET_PDEATHSIG)``); the nodes close cleanly on SIGTERM."""
    PR_SET_PDEATHSIG = 1
    ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def _child_setup(nice: int | None, cpus: set[int] | None = None) -> Any:
    """The child's set-up before exec: :func:`_terminate_with_parent`, the nice value ``nice``
    and the CPUs ``cpus`` when given (every thread the process starts inherits both)."""
    def setup() -> None:
        _terminate_with_parent()
        if nice is not None:
            set_nice(nice)
        if cpus is not None:
            os.sched_setaffinity(0, cpus)

    return setup


def _last_line(path: Path) -> str:
    try:
        lines = [line for line in path.read_text(errors="replace").splitlines() if line.strip()]
    except OSError:
        return ""
    errors = [line.removeprefix("error: ") for line in lines if line.startswith("error:")]
    return (errors or lines or [""])[-1]


class ProcessGraph:
    """Each node in its own process."""

    def __init__(self, plan: RunPlan, parameter_files: dict[str, Path], log_dir: Path,
                 executor_kind: str = "single", domain_id: int | None = None) -> None:
        self.plan = plan
        self.domain_id = domain_id
        self.parameter_files = parameter_files
        self.log_dir = log_dir
        self.executor_kind = executor_kind
        self.processes: dict[str, subprocess.Popen] = {}
        #: Real-time mode: nice value per process (:data:`REALTIME_NICE`), or empty where the
        #: machine refuses it; how, in words, in :attr:`scheduling`.
        self.nice: dict[str, int] = {}
        self.scheduling = "lockstep: ordinary scheduling"
        if plan.realtime:
            refused = realtime_scheduling_refused()
            if refused is None:
                self.nice = dict(REALTIME_NICE)
                self.scheduling = ("real time: plant, mocap emulator and flight stack at nice "
                                   "−20 (the emulator and flight stack on the last core), wind "
                                   "and setpoint −10, the rest 0")
            else:
                self.scheduling = (f"real time: ordinary scheduling (nice −20 refused here: "
                                   f"{refused}); other work on the machine delays the run")

    def commands(self) -> dict[str, list[str]]:
        """Process name → command line, in start order (registry order, the flight stack at
        its first member's place, the plant last)."""
        commands: dict[str, list[str]] = {}
        for name in processes(self.plan.parameters):
            if name == FLIGHT_STACK_PROCESS:
                members = flight_stack_members(self.plan.parameters)
                files = [a for m in members
                         for a in ("--params-file", str(self.parameter_files[m]))]
                commands[name] = [resolve_executable("stvtol_bringup", "flight_stack"),
                                  *members, "--ros-args", *files]
            else:
                spec = NODES[name]
                commands[name] = [resolve_executable(spec.package, spec.executable),
                                  "--ros-args", "--params-file", str(self.parameter_files[name])]
        return commands

    def start(self) -> None:
        """Spawn every process (:meth:`commands`)."""
        self.log_dir.mkdir(parents=True, exist_ok=True)
        environment = dict(os.environ)
        environment.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        environment["PYTHONUNBUFFERED"] = "1"
        if self.domain_id is not None:
            environment["ROS_DOMAIN_ID"] = str(self.domain_id)
        environment[EXECUTOR_ENV] = self.executor_kind  # read by stvtol_common.entry.run_node
        # One BLAS thread per process: nine processes share two cores, and OpenBLAS's idle
        # threads spin after each call.
        environment.setdefault("OPENBLAS_NUM_THREADS", "1")
        for name, command in self.commands().items():
            log = open(self.log_dir / f"{name}.log", "wb")  # noqa: SIM115 - closed in stop()
            self.processes[name] = subprocess.Popen(
                command, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                env=environment, start_new_session=True,
                preexec_fn=_child_setup(self.nice.get(name),
                                        realtime_cpus(name) if self.nice else None))
            log.close()  # the child holds its own descriptor

    def poll(self) -> RunOutcome | None:
        """The outcome once the plant has exited or another node died, else None."""
        plant = self.processes.get("plant")
        for name, process in self.processes.items():
            code = process.poll()
            if code is None or name == "plant":
                continue
            what = (f"process '{name}' ({', '.join(flight_stack_members(self.plan.parameters))})"
                    if name == FLIGHT_STACK_PROCESS else f"node '{name}'")
            return RunOutcome(1, f"{what} exited with status {code} before the end of "
                                 f"the run: {_last_line(self.log_dir / f'{name}.log')}")
        if plant is not None and plant.poll() is not None:
            return RunOutcome(plant.returncode, _last_line(self.log_dir / "plant.log"))
        return None

    def stop(self) -> None:
        """SIGTERM every live node (the recorder after the others), then SIGKILL stragglers.

        SIGTERM, not SIGINT: rclpy shuts the node's context down on either, but SIGINT also
        raises KeyboardInterrupt inside whatever callback is running, which the EventsExecutor
        logs at FATAL with a traceback before the node exits normally."""
        order = [n for n in self.processes if n != "recorder"] + (
            ["recorder"] if "recorder" in self.processes else [])
        for group in ([n for n in order if n != "recorder"], ["recorder"]):
            live = [self.processes[n] for n in group if n in self.processes
                    and self.processes[n].poll() is None]
            for process in live:
                process.send_signal(signal.SIGTERM)
            deadline = time.monotonic() + STOP_TIMEOUT_S
            for process in live:
                try:
                    process.wait(timeout=max(0.1, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    process.kill()
                    process.wait()

    def kill(self, name: str) -> None:
        """SIGKILL the process of one node (used by tests)."""
        self.processes[process_of(name)].kill()


class ComposedGraph:
    """Every node in this process on one executor."""

    def __init__(self, plan: RunPlan, parameter_files: dict[str, Path], context: Any) -> None:
        self.plan = plan
        self.parameter_files = parameter_files
        self.context = context
        self.nodes: dict[str, Any] = {}
        self.outcome: RunOutcome | None = None

    def start(self) -> None:
        """Construct every node with its params file (as ``--ros-args --params-file``); the
        flight stack's members with one intra-process hand-over
        (:func:`stvtol_bringup.flight_stack.build`)."""
        def arguments(name: str) -> dict[str, Any]:
            return {"context": self.context,
                    "cli_args": ["--ros-args", "--params-file", str(self.parameter_files[name])]}

        for name in processes(self.plan.parameters):
            try:
                if name == FLIGHT_STACK_PROCESS:
                    members = flight_stack_members(self.plan.parameters)
                    built = flight_stack.build(members, {m: arguments(m) for m in members})
                    self.nodes.update(zip(members, built, strict=True))
                else:
                    self.nodes[name] = flight_stack.node_class(name)(**arguments(name))
            except ValueError as error:
                what = "process" if name == FLIGHT_STACK_PROCESS else "node"
                raise RuntimeError(f"{what} '{name}' failed to start: {error}") from error

    def node_of(self, error: BaseException) -> str:
        """Which of our nodes a callback exception came from (by the frames' ``self``)."""
        for frame, _ in traceback.walk_tb(error.__traceback__):
            owner = frame.f_locals.get("self")
            for name, node in self.nodes.items():
                if owner is node:
                    return name
        return "unknown node"

    def poll(self) -> RunOutcome | None:
        """The outcome once recorded by :meth:`spin_once`, else None."""
        return self.outcome

    def spin_once(self, executor: Any, timeout: float) -> None:
        """Spin once, turning the plant's ``RunFinished`` (stored by StvtolNode) or any node's
        exception into the run's outcome."""
        try:
            executor.spin_once(timeout_sec=timeout)
        except Exception as error:  # noqa: BLE001 - a node died: report which and why
            self.outcome = RunOutcome(1, f"node '{self.node_of(error)}' failed: "
                                         f"{type(error).__name__}: {error}")
            return
        finished = first_run_finished(self.nodes.values())
        if finished is not None and self.outcome is None:
            self.outcome = RunOutcome(finished.status, finished.reason)

    def stop(self) -> None:
        """Close every node (the recorder last, so its bag is complete)."""
        for name in [n for n in self.nodes if n != "recorder"] + (
                ["recorder"] if "recorder" in self.nodes else []):
            node = self.nodes[name]
            close = getattr(node, "close", None)
            if callable(close):
                close()
            node.destroy_node()
        self.nodes.clear()


def supervise(
    plan: RunPlan,
    graph: ProcessGraph | ComposedGraph,
    runner: RunnerNode,
    executor: Any,
    start_timeout_s: float = 60.0,
    run_timeout_s: float | None = None,
    stop: threading.Event | None = None,
) -> RunOutcome:
    """Gate, run and stop ``graph``; returns how the run ended.

    ``stop`` ends the run like Ctrl-C once set: how a run in a worker thread, which never sees
    KeyboardInterrupt, is interrupted (:func:`stvtol_bringup.experiments.run_plans`).
    """
    started = time.monotonic()
    deadline = started + start_timeout_s
    outcome: RunOutcome | None = None
    spin = (graph.spin_once if isinstance(graph, ComposedGraph)
            else lambda ex, timeout: ex.spin_once(timeout_sec=timeout))
    try:
        graph.start()
        while outcome is None:
            if stop is not None and stop.is_set():
                raise KeyboardInterrupt
            spin(executor, 0.02)
            outcome = graph.poll()
            if outcome is not None:
                break
            now = time.monotonic()
            if not runner.released:
                missing = runner.missing()
                if not missing and (incompatible := runner.incompatible()):
                    outcome = RunOutcome(1, f"graph cannot run: {'; '.join(incompatible[:6])}")
                elif not missing:
                    runner.release()
                    if run_timeout_s is not None:
                        deadline = now + run_timeout_s
                    else:
                        deadline = float("inf")
                elif now > deadline:
                    outcome = RunOutcome(1, f"graph not connected after {start_timeout_s:g} s: "
                                            f"{'; '.join(missing[:6])}")
            elif now > deadline:
                outcome = RunOutcome(1, f"run did not finish within {run_timeout_s:g} s")
    except (KeyboardInterrupt, ExternalShutdownException):
        # rclpy's own SIGINT handler shuts the context down (ExternalShutdownException).
        outcome = RunOutcome(130, "interrupted (Ctrl-C): nodes stopped, bag closed")
    except RuntimeError as error:  # a composed node failed to construct
        outcome = RunOutcome(1, str(error))
    finally:
        if isinstance(graph, ComposedGraph):
            # The plant ended the run inside a callback: let the other nodes (the recorder
            # above all) take what is still queued for them before they are closed.
            drain_until = time.monotonic() + COMPOSED_DRAIN_S
            while time.monotonic() < drain_until:
                executor.spin_once(timeout_sec=0.02)
        graph.stop()
        runner.close()
    outcome.wall_time_s = time.monotonic() - started
    outcome.real_time_factor = runner.real_time_factor()
    return outcome
