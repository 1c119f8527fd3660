"""``stvtol-campaign``: run, resume, report and replay Monte Carlo campaigns.

    stvtol-campaign run <campaign.yaml> [--out results/<name>] [--scheduler tcp://host:8786]
                        [--workers N] [--replay N] [--no-progress]
    stvtol-campaign report <results dir>          # rebuild report.md + figures from runs.csv
    stvtol-campaign replay <results dir> [--runs N] [--duration S]
    stvtol-campaign check <campaign.yaml>         # validate, print the run count

Exit status 0 on success (diverged or failed runs are results, not errors), 1 with
``error: …`` on an invalid campaign file or results directory, 2 when a replay disagrees.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from stvtol_campaign.spec import CampaignError, CampaignSpec, load_campaign


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="stvtol-campaign", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run (or resume) a campaign")
    run.add_argument("campaign", type=Path)
    run.add_argument("--out", type=Path, help="results directory (default results/<name>)")
    run.add_argument("--scheduler", help="address of an existing Dask scheduler, e.g. "
                     "tcp://host:8786 (default: an embedded LocalCluster)")
    run.add_argument("--workers", type=int, help="LocalCluster worker processes (default: "
                     "the number of CPUs)")
    run.add_argument("--replay", type=int, help="graph replays of sampled runs (default: the "
                     "file's replay.runs)")
    run.add_argument("--no-progress", action="store_true")
    report = sub.add_parser("report", help="rebuild the report of a results directory")
    report.add_argument("results", type=Path)
    replay = sub.add_parser("replay", help="replay sampled runs through the ROS graph")
    replay.add_argument("results", type=Path)
    replay.add_argument("--runs", type=int, default=None)
    replay.add_argument("--duration", type=float, default=None)
    check = sub.add_parser("check", help="validate a campaign file")
    check.add_argument("campaign", type=Path)
    return parser


def _spec_of(results: Path) -> CampaignSpec:
    path = results / "campaign.yaml"
    if not path.is_file():
        raise CampaignError(f"{results}: not a campaign results directory (no campaign.yaml)")
    return load_campaign(path)


def _report(spec: CampaignSpec, results: Path, wall_s: float | None = None) -> Path:
    from stvtol_campaign.report import write_report
    from stvtol_campaign.results import TABLE, read_csv

    table = results / TABLE
    if not table.is_file():
        raise CampaignError(f"{results}: no {TABLE} (run the campaign first)")
    rows = read_csv(table)
    notes = [f"Table: `{TABLE}` (one row per run, every docs/design.md §9 metric)."]
    if wall_s is not None:
        notes.append(f"Wall time of this invocation: {wall_s:.1f} s.")
    return write_report(rows, list(spec.grid), spec.report_metrics, results, spec.name,
                        spec.description, notes)


def _replay(spec: CampaignSpec, results: Path, runs: int, duration: float) -> int:
    from stvtol_campaign.replay import replay_sample
    from stvtol_campaign.results import TABLE, read_csv

    rows = read_csv(results / TABLE)
    compared = replay_sample(rows, list(spec.grid), runs, duration, results, spec.t_start_s,
                             spec.window_s)
    for item in compared:
        print(f"replay {item.label}: {'agrees' if item.agrees else 'DISAGREES'}"
              f"{'' if item.ok else ' (' + item.reason + ')'}")
    print(f"replay report: {results / 'replay.md'}")
    return 0 if all(item.agrees for item in compared) else 2


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    args = _parser().parse_args(argv)
    try:
        if args.command == "check":
            spec = load_campaign(args.campaign)
            print(f"{spec.source}: campaign '{spec.name}': {len(spec.configurations())} "
                  f"configurations × {len(spec.seeds)} seeds = {spec.run_count} runs")
            return 0
        if args.command == "run":
            from stvtol_campaign.execute import run_campaign

            spec = load_campaign(args.campaign)
            out = args.out or Path("results") / spec.name
            outcome = run_campaign(spec, out, scheduler=args.scheduler, workers=args.workers,
                                   show_progress=not args.no_progress)
            report = _report(spec, out, outcome.wall_s)
            from stvtol_campaign.report import status_counts

            tally = ", ".join(f"{n} {status}" for status, n in
                              status_counts(outcome.rows).items())
            print(f"{spec.name}: {len(outcome.rows)} runs ({outcome.shards_run} shard(s) run, "
                  f"{outcome.shards_skipped} already done) in {outcome.wall_s:.1f} s; "
                  f"{tally or 'no runs'}")
            print(f"table: {outcome.table}\nreport: {report}")
            runs = spec.replay_runs if args.replay is None else args.replay
            if runs:
                return _replay(spec, out, runs, spec.replay_duration_s)
            return 0
        spec = _spec_of(args.results)
        if args.command == "report":
            print(f"report: {_report(spec, args.results)}")
            return 0
        runs = args.runs if args.runs is not None else max(1, spec.replay_runs)
        duration = args.duration if args.duration is not None else spec.replay_duration_s
        return _replay(spec, args.results, runs, duration)
    except (CampaignError, ValueError, OSError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted: finished shards are kept; run again to resume", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
