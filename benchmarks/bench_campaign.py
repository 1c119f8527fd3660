#!/usr/bin/env python3
"""Monte Carlo campaign speed: run-ticks per second, single vs batch vs Dask.

A run-tick is one 5 ms control tick of one run (plant at 1 kHz RK4, FAWG, mocap emulator +
bridge estimator, SCFO, ESMC: the paper_fawg_hover graph as one batch loop). Prints:

1. single run (batch of 1) and one batch of 50 in this process;
2. a campaign of 100 seeds in shards of 50 on an embedded 2-worker LocalCluster (wall time
   including the cluster's start; short runs, so the start dominates);
3. without ``--quick``: the measured wall time of the 100-seed × 90 s FAWG campaign
   (SSMC/SCFO, shards of 50, cluster start included).

Not a test: nothing is asserted. On a shared machine the figures move by ±30 %.

    .venv/bin/python benchmarks/bench_campaign.py [--quick]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

CAMPAIGN = """
campaign: bench
scenarios: [paper_fawg_hover]
duration_s: {duration}
controllers: [ssmc]
observers: [scfo]
seeds: {{start: 1, count: {count}}}
shard_size: 50
"""


def batch_rate(seeds: int, seconds: float) -> float:
    """Run-ticks per second of one in-process batch of ``seeds`` runs."""
    from stvtol_campaign.loop import run_batch
    from stvtol_campaign.planning import setup_for

    setup = setup_for("paper_fawg_hover", "ssmc", "scfo", {}, duration_s=seconds)
    run_batch(setup, [1], n_ticks=5)  # warm-up (imports, caches)
    started = time.perf_counter()
    traces = run_batch(setup, list(range(1, seeds + 1)))
    wall = time.perf_counter() - started
    return float(traces.ticks.sum()) / wall


def campaign_wall(count: int, seconds: float, workers: int = 2) -> tuple[float, int]:
    """(wall time [s], run-ticks) of a ``count``-seed campaign on a fresh LocalCluster."""
    from stvtol_campaign.execute import run_campaign
    from stvtol_campaign.spec import load_campaign

    with tempfile.TemporaryDirectory(prefix="stvtol-bench-campaign-") as scratch:
        path = Path(scratch) / "bench.yaml"
        path.write_text(CAMPAIGN.format(duration=seconds, count=count))
        spec = load_campaign(path)
        started = time.perf_counter()
        outcome = run_campaign(spec, Path(scratch) / "out", workers=workers,
                               show_progress=False)
        wall = time.perf_counter() - started
    return wall, int(sum(row["ticks"] for row in outcome.rows))


def main() -> int:
    """Print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="shorter runs")
    args = parser.parse_args()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    seconds = 1.0 if args.quick else 3.0
    print(f"campaign loop, paper_fawg_hover SSMC/SCFO, {seconds:g} s of sim time per run "
          f"({os.cpu_count()} CPUs, shared machine)")
    single = batch_rate(1, seconds)
    batch = batch_rate(50, seconds)
    print(f"   single run:           {single:8.0f} run-ticks/s (real-time factor "
          f"{single / 200:.2f})")
    print(f"   batch of 50:          {batch:8.0f} run-ticks/s ({batch / single:.1f}× single)")
    wall, ticks = campaign_wall(100, seconds)
    rate = ticks / wall
    print(f"   Dask, 2 workers:      {rate:8.0f} run-ticks/s (100 seeds in 2 shards of 50, "
          f"{wall:.1f} s wall incl. cluster start; {rate / single:.1f}× single)")
    if not args.quick:
        wall, ticks = campaign_wall(100, 90.0)
        print(f"   100 seeds × 90 s FAWG campaign: {wall:.1f} s wall incl. cluster start "
              f"({ticks / wall:.0f} run-ticks/s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
