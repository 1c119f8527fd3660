"""Entry point shared by every node executable (``ros2 run <pkg> <exe> --ros-args …``).

Keeps DDS on loopback unless the caller says otherwise, lets rclpy parse ``--ros-args``, spins
the node on the executor named by ``STVTOL_EXECUTOR`` (``single``, the default, or ``events``;
an environment variable because ``ros2 run`` has no executor option) and turns the outcome
into an exit status: 0 when the node
finished its run, 1 with ``error: <node>: <reason>`` on stderr when it failed (bad parameters,
a malformed or missing ``--params-file`` included; no traceback), 130 on Ctrl-C.
"""

from __future__ import annotations

import gc
import os
import re
import sys
from collections.abc import Callable, Sequence

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_INTERRUPTED = 130
#: Environment variable choosing a node process's executor: "single" (rclpy's
#: SingleThreadedExecutor, the default) or "events" (rclpy.experimental.EventsExecutor).
EXECUTOR_ENV = "STVTOL_EXECUTOR"
#: Longest wait [s] of one spin_once before the loop checks shutdown and the end of the run.
SPIN_TIMEOUT_S = 0.1
#: rcl appends the C source location of every error ("…, at /project/src/parse.c:782"); a user
#: needs the parser's message and the file, not where in rcl it was raised.
_RCL_SOURCE_LOCATION = re.compile(r",? at /\S+\.c:\d+")


class RunFinished(Exception):  # noqa: N818 - a control-flow signal, not an error
    """Raised inside a callback when the node's run is over (``status`` 0 = success)."""

    def __init__(self, reason: str, status: int = EXIT_OK) -> None:
        super().__init__(reason)
        self.reason = reason
        self.status = status


def _named(name: str, reason: str) -> str:
    """``reason`` prefixed with ``name: `` unless it names the node already (ParameterError)."""
    return reason if reason.startswith(f"{name}:") else f"{name}: {reason}"


def run_node(
    make_node: Callable[[], object | Sequence[object]],
    argv: Sequence[str] | None = None,
    executor_kind: str = "single",
) -> int:
    """Initialise rclpy with ``argv``, build the node, spin it, and return the exit status.

    ``make_node`` is called after ``rclpy.init`` and returns the node, or the nodes of one
    process (all spun on one executor; the first to finish its run ends them all). It may
    raise ``ValueError`` (bad parameters) or an rclpy ``ParameterException`` (a params-file
    value of the wrong type): the message is
    printed as ``error: <node>: …`` and the status is 1, ``<node>`` being the executable's name.
    ``rclpy.init`` itself refuses arguments it cannot parse — a params file that is not valid
    YAML, or is missing — with an ``RCLError``; that is reported the same way. A callback that
    raises :class:`RunFinished` (stored by :class:`stvtol_common.node.StvtolNode`) ends the spin
    with that status; SIGINT/SIGTERM end it with 130.
    """
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.impl.implementation_singleton import rclpy_implementation

    from stvtol_common.node import first_run_finished

    args = list(sys.argv if argv is None else argv)
    name = os.path.basename(args[0]) if args else "node"
    try:
        rclpy.init(args=args)
    except rclpy_implementation.RCLError as error:
        # The --ros-args did not parse (e.g. a malformed --params-file): the rcl context was
        # never created, so there is nothing to shut down.
        reason = _RCL_SOURCE_LOCATION.sub("", str(error))
        print(f"error: {name}: cannot start: {reason}", file=sys.stderr, flush=True)
        return EXIT_FAILURE
    nodes: list[object] = []
    status = EXIT_OK
    try:
        made = make_node()
        nodes = list(made) if isinstance(made, (list, tuple)) else [made]
        # What exists now (modules, compiled kernels, the nodes) lives as long as the process:
        # moved out of the cyclic collector's reach, so no tick ever pays a full collection
        # over it (≈ 75 ms for the ≈ 10⁵ objects of a flight-stack process on the 2-core VM;
        # 7 µs after the freeze).
        gc.collect()
        gc.freeze()
        executor_kind = os.environ.get(EXECUTOR_ENV, executor_kind)
        if executor_kind == "events":
            from rclpy.experimental import EventsExecutor

            executor = EventsExecutor()
        elif executor_kind == "single":
            executor = SingleThreadedExecutor()
        else:
            raise ValueError(f"{EXECUTOR_ENV}={executor_kind!r}: expected 'single' or 'events'")
        for node in nodes:
            executor.add_node(node)
        # The executor dispatches events until the node's run has finished (StvtolNode's
        # finished_future) or SPIN_TIMEOUT_S has passed, when Python regains control to see
        # SIGINT/SIGTERM (rclpy shuts the context down). One Python call per timeout, not one
        # per event (spin_once), which costs measurably more CPU per tick (docs/performance.md).
        finished_future = _first_finished(nodes)
        while rclpy.ok():
            try:
                if finished_future is None:
                    executor.spin_once(timeout_sec=SPIN_TIMEOUT_S)
                else:
                    executor.spin_until_future_complete(finished_future,
                                                        timeout_sec=SPIN_TIMEOUT_S)
            except rclpy_implementation.RCLError:
                # A signal's handler shut the context down between rclpy.ok() and the
                # executor building its wait set ("the given context is not valid"): an
                # interruption like any other.
                if rclpy.ok():
                    raise
                break
            if (finished := first_run_finished(nodes)) is not None:
                raise finished
        status = EXIT_INTERRUPTED
    except RunFinished as finished:
        status = finished.status
        stream = sys.stdout if status == EXIT_OK else sys.stderr
        print(finished.reason if status == EXIT_OK else f"error: {_named(name, finished.reason)}",
              file=stream, flush=True)
    except (KeyboardInterrupt, ExternalShutdownException):
        status = EXIT_INTERRUPTED
    except (ValueError, ParameterException) as error:
        print(f"error: {_named(name, str(error))}", file=sys.stderr, flush=True)
        status = EXIT_FAILURE
    finally:
        for node in nodes:
            close = getattr(node, "close", None)
            if callable(close):
                close()
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return status


def _first_finished(nodes: Sequence[object]) -> object | None:
    """A future done once any of ``nodes`` has finished its run (their ``finished_future``);
    None when none of them has one."""
    futures = [f for node in nodes if (f := getattr(node, "finished_future", None)) is not None]
    if len(futures) <= 1:
        return futures[0] if futures else None
    from rclpy.task import Future

    first = Future()
    for future in futures:
        future.add_done_callback(lambda done: first.done() or first.set_result(done.result()))
    return first
