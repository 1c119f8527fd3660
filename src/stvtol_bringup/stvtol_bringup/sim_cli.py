"""``stvtol-sim``: run a scenario's node graph (docs/design.md §1, §4, §10).

    stvtol-sim run <scenario> [--controller ssmc|pid] [--observer scfo|leso|lesof] [--seed N]
                              [--out DIR] [--composed] [--executor single|events] [--realtime]
                              [--foxglove [PORT]]
    stvtol-sim replay BAG [--observer scfo leso lesof] [--omega-o W …] [--out DIR]
    stvtol-sim list

A run writes ``DIR`` (default ``bags/<scenario>/<controller>_<observer>_seed<N>``) holding
``bag/`` (the rosbag2/MCAP recording), ``params/`` (one ros__parameters file per node, exactly
what each node was started with) and ``logs/`` (process mode: each node's output). Exit status
0 when the run completed; 1 with the reason (which node, what happened) otherwise; 130 on
Ctrl-C (the bag is still closed properly).
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import sys
import threading
from collections.abc import Sequence
from pathlib import Path

from stvtol_bringup.experiments import EXPERIMENTS, run_experiments
from stvtol_bringup.foxglove_view import FoxgloveError
from stvtol_bringup.launch import ComposedGraph, ProcessGraph, RunOutcome, supervise
from stvtol_bringup.runner_node import RunnerNode
from stvtol_bringup.scenario import (
    CONTROLLERS,
    OBSERVERS,
    RunPlan,
    ScenarioError,
    builtin_scenarios,
    load_scenario,
    plan_run,
)
from stvtol_common.domain import reserve_domain_id


def prepare_run_directory(plan: RunPlan, run_dir: Path) -> dict[str, Path]:
    """Create ``run_dir`` (replacing an earlier run of the same plan) and the params files."""
    if run_dir.exists():
        shutil.rmtree(run_dir)
    run_dir.mkdir(parents=True)
    return plan.write_parameter_files(run_dir / "params")


def execute(
    plan: RunPlan,
    run_dir: Path,
    composed: bool = False,
    executor_kind: str = "single",
    show_progress: bool = True,
    start_timeout_s: float = 60.0,
    run_timeout_s: float | None = None,
    domain_id: int | None = None,
    progress_position: int | None = None,
    stop: threading.Event | None = None,
    foxglove_port: int | None = None,
) -> RunOutcome:
    """Run one planned graph in a ROS context of its own; returns the outcome.

    The graph runs in ROS domain ``domain_id``; when None, ``ROS_DOMAIN_ID`` when set (tests,
    campaigns), else a free domain is reserved for the run. ``os.environ`` is not changed, so
    several runs can go at once from threads, each in a domain of its own
    (:func:`stvtol_bringup.experiments.run_plans`); ``progress_position`` is then the row of
    the run's progress bar, and setting ``stop`` interrupts the run as Ctrl-C would.
    ``foxglove_port``: also serve the live view there (0 = any free port), the ``foxglove``
    node in a process of its own (log ``logs/foxglove.log``), started before the graph and
    stopped after it; it cannot be started → FoxgloveError, nothing run.
    """
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _raise_interrupt)  # SIGTERM stops a run like Ctrl-C
    reservation = None
    if domain_id is None and "ROS_DOMAIN_ID" in os.environ:
        domain_id = int(os.environ["ROS_DOMAIN_ID"])
    elif domain_id is None:
        reservation = reserve_domain_id()
        domain_id = reservation.domain_id
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    parameter_files = prepare_run_directory(plan, run_dir)
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    view = None
    try:
        if foxglove_port is not None:
            from stvtol_bringup.foxglove_view import ViewProcess

            view = ViewProcess(foxglove_port, run_dir / "logs", domain_id)
            if show_progress:
                print(f"stvtol-sim: live view on ws://127.0.0.1:{view.port} (Foxglove: open "
                      "connection → Foxglove WebSocket)", flush=True)
        if executor_kind == "events":
            from rclpy.experimental import EventsExecutor

            executor = EventsExecutor(context=context)
        else:
            executor = SingleThreadedExecutor(context=context)
        runner = RunnerNode(plan.parameters, plan.run_info(), plan.scenario.duration_s,
                            show_progress=show_progress, context=context,
                            progress_label=None if progress_position is None
                            else f"{plan.scenario.name} {plan.display_label or plan.label}",
                            progress_position=progress_position)
        executor.add_node(runner)
        if composed:
            graph = ComposedGraph(plan, parameter_files, context)
            original_start = graph.start

            def start_and_add() -> None:
                original_start()
                for node in graph.nodes.values():
                    executor.add_node(node)

            graph.start = start_and_add  # type: ignore[method-assign]
        else:
            graph = ProcessGraph(plan, parameter_files, run_dir / "logs", executor_kind,
                                 domain_id)
            if plan.realtime and show_progress:
                print(f"stvtol-sim: {graph.scheduling}", flush=True)
        outcome = supervise(plan, graph, runner, executor, start_timeout_s, run_timeout_s, stop)
        executor.remove_node(runner)
        runner.destroy_node()
        executor.shutdown()
    finally:
        if view is not None:
            view.stop()
        rclpy.shutdown(context=context)
        if reservation is not None:
            reservation.release()
    return outcome


def _raise_interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="stvtol-sim", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    run = commands.add_parser("run", help="run one scenario")
    run.add_argument("scenario", help="built-in scenario name or scenario YAML path")
    run.add_argument("--controller", choices=sorted(CONTROLLERS))
    run.add_argument("--observer", choices=OBSERVERS)
    run.add_argument("--seed", type=int)
    run.add_argument("--out", type=Path, help="run directory (default bags/<scenario>/<label>)")
    run.add_argument("--composed", action="store_true",
                     help="all nodes in this process on one executor (default: one process "
                          "per node, as ros2 run, the flight stack's three nodes one process)")
    run.add_argument("--executor", choices=("single", "events"), default="single",
                     help="rclpy executor of every node (and of the composed process): "
                          "SingleThreadedExecutor or the experimental EventsExecutor (faster)")
    run.add_argument("--realtime", action="store_true", help="wall-clock timing (not lockstep)")
    run.add_argument("--duration", type=float, help="override the scenario's duration [s]")
    run.add_argument("--foxglove", type=int, nargs="?", const=8765, metavar="PORT",
                     help="serve the live view on ws://127.0.0.1:PORT (default 8765; 0 = any "
                          "free port) for Foxglove: every topic, the scene, the shipped layout")
    commands.add_parser("list", help="list the built-in scenarios and experiments")
    replay = commands.add_parser("replay", help="feed a recorded run's measurements into "
                                 "observers in lockstep, record and score their estimates")
    replay.add_argument("bag", type=Path, help="bag directory (or the run directory with bag/)")
    replay.add_argument("--observer", nargs="+", choices=OBSERVERS,
                        help="observers to run (default: scfo leso lesof)")
    replay.add_argument("--omega-o", type=float, nargs="+", metavar="W",
                        help="observer bandwidth [rad/s]: one for all or one per observer "
                             "(default: the run's)")
    replay.add_argument("--out", type=Path, help="output directory (default <run dir>/replay)")
    experiment = commands.add_parser("experiment", help="run a built-in experiment and report")
    experiment.add_argument("name", choices=sorted(EXPERIMENTS))
    experiment.add_argument("--seeds", type=int, nargs="+", help="default: the scenario's")
    experiment.add_argument("--root", type=Path, default=Path("bags"), help="bags root")
    experiment.add_argument("--composed", action="store_true")
    experiment.add_argument("--duration", type=float, help="override the duration [s]")
    experiment.add_argument("--no-figures", action="store_true")
    experiment.add_argument("--executor", choices=("single", "events"), default="single")
    experiment.add_argument("--jobs", type=int, default=1,
                            help="graphs running at once, each in a ROS domain of its own")
    return parser


def run_experiment_command(args: argparse.Namespace) -> int:
    """``stvtol-sim experiment``: every configuration × seed, then the report."""
    experiment = EXPERIMENTS[args.name]
    if args.jobs < 1:
        print(f"error: --jobs must be at least 1, got {args.jobs}", file=sys.stderr)
        return 1
    results = run_experiments(
        [experiment], args.root,
        lambda plan, run_dir, **slot: execute(plan, run_dir, composed=args.composed,
                                              executor_kind=args.executor, **slot),
        args.seeds, args.duration, figures=not args.no_figures, jobs=args.jobs)
    runs, report = results[experiment.name]
    failed = [run for run in runs if not run.outcome.ok]
    for run in failed:
        print(f"error: {run.configuration.label} seed {run.plan.seed}: {run.outcome.reason}",
              file=sys.stderr)
    if failed:
        counts: dict[str, int] = {}
        for run in runs:
            counts[run.outcome.outcome.value] = counts.get(run.outcome.outcome.value, 0) + 1
        print(f"{experiment.name}: {len(runs)} runs: "
              + ", ".join(f"{n} {word}" for word, n in counts.items()), file=sys.stderr)
    if report is not None:
        print(report.summary())
        print(f"report: {args.root / experiment.name / 'report' / 'report.md'}")
    if any(run.outcome.interrupted for run in runs):
        return 130
    return 1 if failed or report is None else 0


def restore_ctrl_c() -> None:
    """Make Ctrl-C (SIGINT) stop the command whatever the parent process left: a
    non-interactive shell starts a background job (``make test &``) with SIGINT ignored, and
    Python keeps an inherited SIG_IGN instead of raising KeyboardInterrupt."""
    signal.signal(signal.SIGINT, signal.default_int_handler)


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point."""
    restore_ctrl_c()
    args = _parser().parse_args(argv)
    if args.command == "list":
        for name, path in builtin_scenarios().items():
            print(f"scenario   {name:20s} {load_scenario(path).description}")
        for name, experiment in EXPERIMENTS.items():
            labels = ", ".join(c.label for c in experiment.configurations)
            print(f"experiment {name:20s} {labels} on {experiment.scenario}")
        return 0
    if args.command == "replay":
        from stvtol_bringup.replay import replay_command

        return replay_command(args)
    if args.command == "experiment":
        try:
            return run_experiment_command(args)
        except ScenarioError as error:
            print(f"error: {error}", file=sys.stderr)
            return 1
    if args.foxglove is not None and not 0 <= args.foxglove <= 65535:
        print(f"error: foxglove: port {args.foxglove} is not in 0..65535", file=sys.stderr)
        return 1
    try:
        scenario = load_scenario(args.scenario)
        if args.duration:
            from dataclasses import replace

            scenario = replace(scenario, duration_s=args.duration)
        plan = plan_run(scenario, Path("bags"), args.controller, args.observer, args.seed,
                        args.realtime)
        run_dir = args.out or Path("bags") / scenario.name / plan.label
        plan.parameters.get("recorder", {})["output"] = str(run_dir / "bag")
    except ScenarioError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    print(f"stvtol-sim: {scenario.name} ({plan.controller}/{plan.observer}, seed {plan.seed}, "
          f"{'composed' if args.composed else 'one process per node'}, "
          f"{'real time' if args.realtime else 'lockstep'}) → {run_dir}")
    try:
        outcome = execute(plan, run_dir, args.composed, args.executor,
                          foxglove_port=args.foxglove)
    except (ScenarioError, FoxgloveError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    stream = sys.stdout if outcome.ok else sys.stderr
    print(f"{'done' if outcome.ok else 'error'}: {outcome.reason} [{outcome.outcome}] "
          f"(wall {outcome.wall_time_s:.1f} s, real-time factor {outcome.real_time_factor:.2f})",
          file=stream)
    return outcome.status
