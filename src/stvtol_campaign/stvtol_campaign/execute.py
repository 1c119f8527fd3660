"""Run a campaign's shards on Dask distributed, resumably, with a progress bar.

Scheduler: an embedded ``LocalCluster`` (``workers`` processes, one thread each — the shards
are numpy-bound Python, so processes, not threads, use the cores), or an existing cluster when
``scheduler`` is an address (``tcp://host:8786``). Each unfinished shard is one task
(:func:`stvtol_campaign.shards.run_shard`); the client stores each result as it arrives, so
Ctrl-C or a lost client leaves every finished shard on disk and the next ``run`` skips them.
Workers report run-ticks through a Dask ``Queue`` for the progress bar (best effort: a
progress failure never fails a shard).

Results do not depend on the number of workers: a shard's rows are a function of its spec
alone (every random source is seeded per run), and the table is sorted by (configuration,
seed).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm

from stvtol_campaign.results import ResultsDirectory
from stvtol_campaign.shards import STATUS_OK, ShardSpec, make_shards, run_shard
from stvtol_campaign.spec import CampaignSpec

#: Client poll period [s] of the progress queue and the finished shards.
POLL_S = 0.5


@dataclass
class CampaignOutcome:
    """What a ``run`` did: the table, counts, and wall time [s]."""

    table: Path
    rows: list[dict[str, Any]]
    shards_total: int
    shards_run: int
    shards_skipped: int
    wall_s: float

    @property
    def failures(self) -> list[dict[str, Any]]:
        """Rows whose status is not ``ok``."""
        return [row for row in self.rows if row["status"] != STATUS_OK]


def _shard_task(shard: ShardSpec, queue_name: str | None) -> list[dict[str, Any]]:
    """Worker side: run one shard, streaming run-ticks to the progress queue."""
    report: Callable[[int], None] | None = None
    if queue_name is not None:
        try:
            from distributed import Queue

            queue = Queue(queue_name)

            def report(run_ticks: int) -> None:
                try:
                    queue.put(int(run_ticks))
                except Exception:  # noqa: BLE001 — progress is best effort
                    pass
        except Exception:  # noqa: BLE001
            report = None
    return run_shard(shard, progress=report)


def _ticks_of(shard: ShardSpec, spec: CampaignSpec) -> int:
    from stvtol_bringup.scenario import load_scenario

    scenario = load_scenario(shard.scenario)
    duration = spec.duration_s or scenario.duration_s
    return round(duration * scenario.control_rate_hz) * len(shard.seeds)


def run_campaign(spec: CampaignSpec, out: Path, scheduler: str | None = None,
                 workers: int | None = None, show_progress: bool = True,
                 client: Any | None = None) -> CampaignOutcome:
    """Run (or resume) ``spec`` into ``out``; returns the outcome with the full table."""
    from distributed import Client, LocalCluster, Queue, as_completed

    started = time.monotonic()
    results = ResultsDirectory(out, spec.name, list(spec.grid))
    (Path(out) / "campaign.yaml").write_text(spec.source.read_text())
    shards = make_shards(spec)
    todo = [shard for shard in shards if not results.finished(shard.key())]
    cluster = None
    own_client = client is None and bool(todo)
    if own_client:
        if scheduler:
            client = Client(scheduler)
        else:
            n = workers or max(1, min(os.cpu_count() or 1, len(todo)))
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                   dashboard_address=":0", host="127.0.0.1")
            client = Client(cluster)
    try:
        if todo:
            _run_on(client, Queue, as_completed, spec, todo, results, show_progress)
    finally:
        if own_client:
            client.close()
            if cluster is not None:
                cluster.close()
    rows = []
    for shard in shards:
        for row in results.load([shard.key()]):
            row["configuration"] = shard.configuration_index
            rows.append(row)
    rows.sort(key=lambda r: (r["configuration"], r["seed"]))
    table = results.write_table(rows)
    return CampaignOutcome(table, rows, len(shards), len(todo), len(shards) - len(todo),
                           time.monotonic() - started)


def _run_on(client: Any, queue_type: Any, as_completed: Any, spec: CampaignSpec,
            todo: list[ShardSpec], results: ResultsDirectory, show_progress: bool) -> None:
    queue_name = f"stvtol-campaign-{os.getpid()}-{time.monotonic_ns()}"
    queue = queue_type(queue_name, client=client)
    total = sum(_ticks_of(shard, spec) for shard in todo)
    bar = tqdm(total=total, unit="run-tick", unit_scale=True, disable=not show_progress,
               desc=f"{spec.name}: {len(todo)} shard(s)", dynamic_ncols=True)
    futures = {client.submit(_shard_task, shard, queue_name, key=f"shard-{shard.key()}",
                             pure=False): shard for shard in todo}
    pending = as_completed(list(futures))
    done = 0
    try:
        while done < len(futures):
            for future in _ready(pending):
                shard = futures[future]
                rows = future.result()
                results.store(shard.key(), rows, {
                    "configuration": shard.configuration.label(), "seeds": list(shard.seeds),
                    "failed": sum(r["status"] != STATUS_OK for r in rows)})
                done += 1
                bar.set_postfix_str(f"{done}/{len(futures)} shards")
            try:
                # batch=True returns at once with whatever is waiting (maybe nothing)
                received = queue.get(batch=True)
            except Exception:  # noqa: BLE001 — progress is best effort
                received = []
            bar.update(sum(received))
            if not received:
                time.sleep(POLL_S)
        bar.update(max(0, bar.total - bar.n))
    finally:
        bar.close()
        for future in futures:
            future.cancel()


def _ready(pending: Any) -> list[Any]:
    """The futures of an ``as_completed`` iterator that have finished (non-blocking)."""
    return list(pending.next_batch(block=False)) if pending.has_ready() else []
