"""Shards: groups of runs of one configuration, vectorised together in one task (docs/design.md §2).

A shard is identified by the SHA-256 of its canonical JSON spec (configuration, duration,
seeds, metric options), so an interrupted campaign recognises the shards it already finished
and a changed campaign file re-runs only what changed. :func:`run_shard` is what a Dask
worker executes: it never raises — a configuration that cannot be built, or a run that fails,
becomes rows with ``status`` ``failed`` and the reason; a run that diverges keeps its metrics
over the recorded part with ``status`` ``diverged``, one that crossed the wind wall's plane
with ``status`` ``hit the wind wall``.
"""

from __future__ import annotations

import hashlib
import json
import traceback
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

from stvtol_campaign.loop import RowsOutOfStepError, run_batch
from stvtol_campaign.metrics import METRICS, batch_metrics
from stvtol_campaign.planning import setup_for
from stvtol_campaign.spec import CampaignSpec, Configuration
from stvtol_dynamics.simulator import Outcome

STATUS_OK, STATUS_DIVERGED, STATUS_FAILED = "ok", "diverged", "failed"
#: A run whose vehicle crossed the fan-array wind generator's wall plane (counted like a
#: divergence: metrics of the recorded part, left out of the statistics).
STATUS_WALL = Outcome.HIT_WIND_WALL.value
#: Statuses of runs the flight ended early (the plant's check).
ENDED_BY_VEHICLE = (STATUS_DIVERGED, STATUS_WALL)


@dataclass(frozen=True)
class ShardSpec:
    """What one task computes: ``seeds`` of one configuration."""

    scenario: str
    controller: str
    observer: str
    point: tuple[tuple[str, float], ...]
    duration_s: float | None
    seeds: tuple[int, ...]
    t_start_s: float
    window_s: float
    configuration_index: int

    def key(self) -> str:
        """SHA-256 (hex, 16 characters) of the canonical spec (the index is not part of it)."""
        data = asdict(self)
        data.pop("configuration_index")
        text = json.dumps(data, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    @property
    def configuration(self) -> Configuration:
        """The configuration this shard belongs to."""
        return Configuration(self.scenario, self.controller, self.observer, self.point)


def make_shards(spec: CampaignSpec) -> list[ShardSpec]:
    """The campaign cut into shards of at most ``shard_size`` seeds per configuration."""
    shards = []
    size = spec.shard_size
    for index, cell in enumerate(spec.configurations()):
        for start in range(0, len(spec.seeds), size):
            shards.append(ShardSpec(cell.scenario, cell.controller, cell.observer, cell.point,
                                    spec.duration_s, tuple(spec.seeds[start:start + size]),
                                    spec.t_start_s, spec.window_s, index))
    return shards


def _base_row(shard: ShardSpec, seed: int) -> dict[str, Any]:
    row: dict[str, Any] = {"configuration": shard.configuration_index,
                           "scenario": shard.scenario, "controller": shard.controller,
                           "observer": shard.observer}
    row.update({key: value for key, value in shard.point})
    row.update(seed=int(seed), shard=shard.key())
    return row


def _failed(shard: ShardSpec, seed: int, reason: str) -> dict[str, Any]:
    row = _base_row(shard, seed)
    row.update(status=STATUS_FAILED, reason=reason, ticks=0, sim_time_s=0.0)
    row.update(dict.fromkeys(METRICS, float("nan")))
    return row


def _rows(shard: ShardSpec, seeds: tuple[int, ...], traces: Any, period_ns: int,
          ) -> list[dict[str, Any]]:
    metrics = batch_metrics(traces, shard.t_start_s, shard.window_s, period_ns)
    rows = []
    for i, seed in enumerate(seeds):
        row = _base_row(shard, seed)
        reason = traces.reason[i]
        wall = traces.outcome[i] is Outcome.HIT_WIND_WALL
        row.update(status=STATUS_OK if reason is None else STATUS_WALL if wall
                   else STATUS_DIVERGED,
                   reason=reason or "", ticks=int(traces.ticks[i]),
                   sim_time_s=float(traces.ticks[i] * period_ns / 1e9))
        row.update(metrics[i])
        rows.append(row)
    return rows


def run_shard(shard: ShardSpec, progress: Callable[[int], None] | None = None,
              ) -> list[dict[str, Any]]:
    """Fly every seed of ``shard`` as one batch and score each run (one row per seed).

    If the batch cannot advance its rows together (:class:`RowsOutOfStepError`) or raises, the
    seeds are re-run one at a time so that only the failing ones are marked failed.
    """
    try:
        setup = setup_for(shard.scenario, shard.controller, shard.observer,
                          dict(shard.point), shard.duration_s)
    except Exception as error:  # noqa: BLE001 — any setup problem fails the shard's runs
        reason = f"setup: {type(error).__name__}: {error}"
        return [_failed(shard, seed, reason) for seed in shard.seeds]
    period_ns = round(1e9 / setup.control_rate_hz)
    try:
        traces = run_batch(setup, shard.seeds, progress=progress)
        return _rows(shard, shard.seeds, traces, period_ns)
    except (RowsOutOfStepError, Exception):  # noqa: BLE001 — isolate the failing runs below
        pass
    rows = []
    for seed in shard.seeds:
        try:
            traces = run_batch(setup, [seed], progress=progress)
            rows.extend(_rows(shard, (seed,), traces, period_ns))
        except Exception as error:  # noqa: BLE001 — recorded with its reason
            last = traceback.extract_tb(error.__traceback__)[-1]
            rows.append(_failed(shard, seed, f"{type(error).__name__}: {error} "
                                f"({last.filename.rsplit('/', 1)[-1]}:{last.lineno})"))
    return rows
