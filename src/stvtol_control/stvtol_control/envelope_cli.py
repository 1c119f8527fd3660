"""``stvtol-envelope``: the hover envelope in a steady belly wind (docs/envelope.md).

    stvtol-envelope --wind-max 8 --step 0.25 --laws esmc pid --out docs/envelope

Every trim per speed, the closed loop of each law linearised at each trim from the project's
cores, loop-at-a-time margins against GM ≥ 6 dB / PM ≥ 45° up to 7 m/s, closed-loop poles;
CSV + Markdown + PNG into ``--out`` (:mod:`stvtol_control.envelope_report`).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from datetime import UTC, datetime
from pathlib import Path

from tqdm import tqdm

from stvtol_control.controller import CONTROL_LAWS
from stvtol_control.envelope import EnvelopeSettings, run_envelope
from stvtol_control.envelope_blas import single_blas_thread
from stvtol_control.envelope_loop import LoopSettings
from stvtol_control.envelope_report import embed, violations, write
from stvtol_dynamics.parameters import load_vehicle_parameters


def parse(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """Command-line options."""
    parser = argparse.ArgumentParser(prog="stvtol-envelope", description=__doc__.splitlines()[0])
    parser.add_argument("--wind-max", type=float, default=8.0, help="largest V [m/s]")
    parser.add_argument("--step", type=float, default=0.25, help="speed step [m/s]")
    parser.add_argument("--laws", nargs="+", default=list(CONTROL_LAWS), choices=CONTROL_LAWS)
    parser.add_argument("--standard-max-wind", type=float, default=7.0,
                        help="the standard applies up to this V [m/s]")
    parser.add_argument("--gm", type=float, default=6.0, help="required gain margin [dB]")
    parser.add_argument("--pm", type=float, default=45.0, help="required phase margin [deg]")
    parser.add_argument("--latency-ticks", type=int, default=1,
                        help="mocap emulator latency [ticks of 5 ms]")
    parser.add_argument("--study-law", action="store_true",
                        help="the study's laws as published (LoopSettings.study_law) instead of "
                             "the node defaults")
    parser.add_argument("--vehicle-file", default=None, help="vehicle YAML (default: packaged)")
    parser.add_argument("--out", type=Path, default=Path("docs/envelope"))
    parser.add_argument("--embed", type=Path, default=None,
                        help="a Markdown page whose end, from its '### Hover envelope' line, "
                             "is replaced by the generated tables (docs/envelope.md)")
    parser.add_argument("--note", default="",
                        help="text added to the report's header (e.g. the commit computed)")
    args = parser.parse_args(argv)
    if not (args.step > 0.0 and args.wind_max >= 0.0):
        parser.error("--step must be > 0 and --wind-max ≥ 0")
    return args


def _progress(bars: list[tqdm]) -> Callable[[str, int], Callable[[], None]]:
    def stage(name: str, total: int) -> Callable[[], None]:
        for bar in bars:
            bar.close()
        bar = tqdm(desc=name, total=total, unit="point", leave=True, file=sys.stderr)
        bars.append(bar)
        return lambda: bar.update(1)
    return stage


def main(argv: Sequence[str] | None = None) -> int:
    """Run the sweep and write the report; exit status 0 (violations are results, not
    errors)."""
    args = parse(argv)
    params = load_vehicle_parameters(args.vehicle_file)
    loop = LoopSettings.study_law() if args.study_law else LoopSettings()
    settings = EnvelopeSettings(
        wind_max=args.wind_max, step=args.step, laws=tuple(args.laws),
        standard_max_wind=args.standard_max_wind, gm_required_db=args.gm,
        pm_required_deg=args.pm, loop=replace(loop, latency_ticks=args.latency_ticks))
    start = time.perf_counter()
    cpu_start = time.process_time()
    bars: list[tqdm] = []
    with single_blas_thread():  # tiny matrices: BLAS threads only cost (envelope_blas)
        envelope = run_envelope(params, settings, _progress(bars))
    for bar in bars:
        bar.close()
    elapsed = time.perf_counter() - start
    cpu = time.process_time() - cpu_start
    stamp = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    machine = (f"{platform.node()} ({platform.machine()}, {os.cpu_count()} CPUs, "
               f"Python {platform.python_version()}, load average "
               f"{', '.join(f'{x:.1f}' for x in os.getloadavg())})")
    header = [f"## Hover envelope, belly wind 0–{args.wind_max:g} m/s in {args.step:g} m/s steps",
              "", f"Computed {stamp} on {machine} in {elapsed:.0f} s ({cpu:.0f} s CPU) by "
              f"`stvtol-envelope --wind-max {args.wind_max:g} --step {args.step:g} --laws "
              f"{' '.join(args.laws)}{' --study-law' if args.study_law else ''}`; mocap "
              f"latency {args.latency_ticks} tick(s); "
              + ("the study's laws." if args.study_law else "the node defaults.")
              + (f" {args.note}" if args.note else "")]
    write(envelope, args.out, header)
    if args.embed is not None:
        embed(args.embed, (args.out / "envelope.md").read_text())
    missed = violations(envelope)
    print(f"stvtol-envelope: {len(envelope.points)} trims, {len(envelope.results)} linearised "
          f"loops, {len(missed)} violations of GM ≥ {args.gm:g} dB / PM ≥ {args.pm:g}°; "
          f"{elapsed:.0f} s; report in {args.out}/envelope.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
