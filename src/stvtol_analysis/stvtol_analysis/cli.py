"""``stvtol-report``: metrics, tables and figures from one or more stvtol bags.

    stvtol-report [LABEL=]BAG ... [-o reports/latest] [--baseline LABEL] [--t-start S]
                  [--window S] [--no-figures]

Runs sharing a label are seeds of one configuration (label: explicit ``LABEL=``, else the run
info's ``label``, else scenario + controller/observer, else the directory name). A directory of
bags stands for every bag in it. Bad input prints ``error: <file>: <problem>`` and exits 1.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import yaml

from stvtol_analysis.errors import AnalysisInputError
from stvtol_analysis.report import make_report, parse_run_argument

DEFAULTS = {"t_start_s": 0.0, "window_s": 1.0, "output": "reports/latest"}


def _load_config(path: Path | None) -> dict[str, object]:
    values = dict(DEFAULTS)
    if path is None:
        return values
    try:
        loaded = yaml.safe_load(path.read_text(encoding="utf8"))
        values.update(loaded["stvtol_report"]["ros__parameters"])
    except (OSError, yaml.YAMLError, KeyError, TypeError) as error:
        raise AnalysisInputError(path, f"not a stvtol_report config ({error})") from None
    return values


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``stvtol-report``."""
    parser = argparse.ArgumentParser(prog="stvtol-report", description=__doc__.split("\n")[0])
    parser.add_argument("bags", nargs="+", help="[LABEL=]BAG directory (or a dir of bags)")
    parser.add_argument("-o", "--output", type=Path, default=None, help="output directory")
    parser.add_argument("--baseline", default=None, help="label the reductions refer to")
    parser.add_argument("--t-start", type=float, default=None, help="ignore t < S [s]")
    parser.add_argument("--window", type=float, default=None,
                        help="sliding-window RMSE window [s]")
    parser.add_argument("--config", type=Path, default=None,
                        help="YAML with stvtol_report: ros__parameters: defaults")
    parser.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    args = parser.parse_args(argv)
    try:
        config = _load_config(args.config)
        window = float(args.window if args.window is not None else config["window_s"])
        t_start = float(args.t_start if args.t_start is not None else config["t_start_s"])
        if not window > 0.0:
            raise AnalysisInputError(Path("--window"), f"must be > 0 s, got {window}")
        out = args.output if args.output is not None else Path(str(config["output"]))
        report = make_report([parse_run_argument(b) for b in args.bags], out,
                             baseline=args.baseline, t_start_s=t_start, window_s=window,
                             figures=not args.no_figures)
    except AnalysisInputError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    print(report.summary())
    print(f"report: {out / 'report.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
