"""Per-run docs/design.md §9 metrics of a batch, computed by ``stvtol_analysis`` itself.

Each batch row becomes a :class:`stvtol_analysis.signals.RunSignals` holding what the graph's
bag would give after alignment (truth, controller reference, observer estimate, true and
estimated disturbance, position and target, on the ground-truth ticks), and
:func:`stvtol_analysis.metrics.run_metrics` scores it — the same numbers ``stvtol-report``
prints for a recorded run, so batch and graph results are directly comparable.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from stvtol_analysis.metrics import run_metrics
from stvtol_analysis.signals import DISTURBANCES, STATES, RunSignals
from stvtol_campaign.loop import BatchTraces

#: Metric columns of the per-run table, in ``run_metrics`` order (units in the README).
METRICS: tuple[str, ...] = (
    *(f"track_{s}" for s in STATES), *(f"est_{s}" for s in STATES),
    *(f"est_{d}" for d in DISTURBANCES), *(f"swrmse_{d}" for d in DISTURBANCES),
    "hover_total", "hover_rmse", "hover_max")


def row_signals(traces: BatchTraces, row: int, label: str = "", seed: int | None = None,
                period_ns: int = 5_000_000) -> RunSignals:
    """Row ``row`` of a batch as the aligned signals of one recorded run."""
    n = int(traces.ticks[row])

    def channels(array: np.ndarray, names: tuple[str, ...]) -> dict[str, np.ndarray]:
        return {name: array[:n, row, i].copy() for i, name in enumerate(names)}

    return RunSignals(
        path=Path(label or f"row{row}"), label=label, seed=seed, run_info={},
        stamps_ns=np.arange(n, dtype=np.int64) * period_ns, t=traces.time[:n].copy(),
        truth=channels(traces.truth, STATES), reference=channels(traces.reference, STATES),
        reference_source=dict.fromkeys(STATES, "controller reference"),
        estimate=channels(traces.estimate, STATES),
        true_disturbance=channels(traces.true_disturbance, DISTURBANCES),
        estimated_disturbance=channels(traces.estimated_disturbance, DISTURBANCES),
        position=traces.position[:n, row].copy(), target=traces.target[:n, row].copy())


def batch_metrics(traces: BatchTraces, t_start_s: float = 0.0, window_s: float = 1.0,
                  period_ns: int = 5_000_000) -> list[dict[str, float]]:
    """``run_metrics`` of every row (transient ``t < t_start_s`` excluded; sliding window
    ``window_s`` [s] for the disturbance-estimate RMSE)."""
    rows = []
    for row in range(traces.truth.shape[1]):
        values = run_metrics(row_signals(traces, row, period_ns=period_ns), t_start_s, window_s)
        rows.append({key: float(values[key]) for key in METRICS})
    return rows
