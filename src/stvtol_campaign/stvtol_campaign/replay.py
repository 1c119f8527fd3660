"""Replay sampled campaign runs through the real ROS graph and compare with the batch.

A replay plans the run exactly as ``stvtol-sim`` would (the campaign's node parameters, the
seed, a plant vehicle file when the point has a model mismatch), executes it composed in
lockstep (:func:`stvtol_bringup.sim_cli.execute`), reads the bag with ``stvtol_analysis``
and compares, over the replay's duration, the graph's trajectories and docs/design.md §9 metrics
with the batch loop's for the same seed.

Agreement tolerance (README "Monte Carlo campaigns"): every state sample (truth, estimate and
reference of X, u, θ, q, Z, w) within :data:`STATE_TOLERANCE` = 1e-6 (m, m/s, rad, rad/s) and
every metric within :data:`METRIC_TOLERANCE` = 1e-6 · max(1, |graph value|). Measured
differences are 1e-12–1e-11 on states and ≤ 3e-9 on the disturbance channels after 3 s
(floating-point round-off: the nodes rotate through ``Rotation.apply`` and pass pitch through
quaternions); the bound keeps three orders of margin over that and stays 1000× below the mocap
noise (1 mm, 2 mrad), so a real difference — a tick off, another seed, an input in a different
order — fails it.
"""

from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from stvtol_analysis.bag_reader import load_run
from stvtol_analysis.metrics import run_metrics
from stvtol_analysis.signals import DISTURBANCES, STATES, build_signals
from stvtol_campaign.loop import run_batch
from stvtol_campaign.metrics import METRICS, row_signals
from stvtol_campaign.planning import (
    expand_aliases,
    make_plan,
    plant_vehicle,
    setup_for,
    vehicle_yaml,
)
from stvtol_dynamics.parameters import load_vehicle_parameters

STATE_TOLERANCE = 1e-6
METRIC_TOLERANCE = 1e-6


@dataclass
class ReplayComparison:
    """One replayed run: largest state differences, metric pairs, and the verdict."""

    label: str
    seed: int
    ok: bool
    reason: str
    state_difference: dict[str, float]
    metrics: dict[str, tuple[float, float]]  # metric → (graph, batch)

    @property
    def agrees(self) -> bool:
        """True when the graph ran and every difference is within tolerance."""
        if not self.ok:
            return False
        if any(not d <= STATE_TOLERANCE for d in self.state_difference.values()):
            return False
        for graph, batch in self.metrics.values():
            if math.isnan(graph) and math.isnan(batch):
                continue
            if not abs(graph - batch) <= METRIC_TOLERANCE * max(1.0, abs(graph)):
                return False
        return True


def _max_difference(graph: np.ndarray, batch: np.ndarray) -> float:
    both = np.isfinite(graph) & np.isfinite(batch)
    if np.any(np.isfinite(graph) != np.isfinite(batch)):
        return float("inf")
    return float(np.max(np.abs(graph[both] - batch[both]))) if np.any(both) else 0.0


def replay_run(scenario: str, controller: str, observer: str, point: dict[str, Any], seed: int,
               duration_s: float, run_dir: Path, t_start_s: float = 0.0,
               window_s: float = 1.0) -> ReplayComparison:
    """Run one configuration and seed through the composed graph and through the batch."""
    from stvtol_bringup.sim_cli import execute

    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    expanded = expand_aliases(point)
    vehicle_file = None
    if any(expanded.get(k) for k in ("mass_mismatch_pct", "inertia_mismatch_pct",
                                     "aero_mismatch_pct")):
        vehicle_file = run_dir / "plant_vehicle.yaml"
        vehicle_file.write_text(vehicle_yaml(plant_vehicle(load_vehicle_parameters(), expanded)))
    plan = make_plan(scenario, controller, observer, seed, point, duration_s,
                     output=run_dir / "bag", plant_vehicle_file=vehicle_file, patient=True)
    label = f"{scenario} {controller}/{observer} seed {seed}"
    outcome = execute(plan, run_dir, composed=True, show_progress=False)
    traces = run_batch(setup_for(scenario, controller, observer, point, duration_s), [seed])
    batch_signals = row_signals(traces, 0)
    batch_metrics = run_metrics(batch_signals, t_start_s, window_s)
    try:
        graph_signals = build_signals(load_run(run_dir / "bag"))
    except Exception as error:  # noqa: BLE001 — reported as a failed replay
        return ReplayComparison(label, seed, False, f"bag unreadable: {error}", {}, {})
    graph_metrics = run_metrics(graph_signals, t_start_s, window_s)
    n = min(len(graph_signals.t), len(batch_signals.t))
    differences: dict[str, float] = {}
    if len(graph_signals.t) != len(batch_signals.t):
        differences["ticks"] = float("inf")
    for part in ("truth", "estimate", "reference"):
        for key in STATES:
            differences[f"{part}.{key}"] = _max_difference(
                getattr(graph_signals, part)[key][:n], getattr(batch_signals, part)[key][:n])
    for key in DISTURBANCES:
        differences[f"true.{key}"] = _max_difference(graph_signals.true_disturbance[key][:n],
                                                     batch_signals.true_disturbance[key][:n])
    metrics = {m: (float(graph_metrics[m]), float(batch_metrics[m])) for m in METRICS}
    reason = outcome.reason or ""
    graph_ok = outcome.ok or (traces.reason[0] is not None and "run stopped" in reason)
    return ReplayComparison(label, seed, graph_ok, reason, differences, metrics)


def replay_sample(rows: list[dict[str, Any]], grid: list[str], count: int, duration_s: float,
                  out: Path, t_start_s: float = 0.0, window_s: float = 1.0,
                  ) -> list[ReplayComparison]:
    """Replay ``count`` runs spread evenly over the table (ok runs first) into ``out``."""
    candidates = [r for r in rows if r["status"] == "ok"] or rows
    if not candidates or count <= 0:
        return []
    step = max(1, len(candidates) // count)
    chosen = candidates[::step][:count]
    results = []
    with tempfile.TemporaryDirectory(prefix="stvtol-replay-") as scratch:
        for i, row in enumerate(chosen):
            point = {g: row[g] for g in grid}
            results.append(replay_run(row["scenario"], row["controller"], row["observer"],
                                      point, int(row["seed"]), duration_s,
                                      Path(scratch) / f"run{i}", t_start_s, window_s))
    write_replay_report(results, Path(out) / "replay.md", duration_s)
    return results


def write_replay_report(results: list[ReplayComparison], path: Path, duration_s: float) -> Path:
    """Markdown table of the replays: largest state difference, worst metric, verdict."""
    lines = ["# Graph replay vs batch", "",
             f"{len(results)} run(s) replayed through the composed ROS graph in lockstep for "
             f"{duration_s:g} s. Tolerance: states ≤ {STATE_TOLERANCE:g} (SI), metrics ≤ "
             f"{METRIC_TOLERANCE:g}·max(1, |value|).", "",
             "| run | largest state difference | worst metric | graph | batch | agrees |",
             "|---|---|---|---|---|---|"]
    for r in results:
        worst_state = max(r.state_difference.items(), key=lambda kv: kv[1],
                          default=("—", float("nan")))
        finite = {m: abs(g - b) for m, (g, b) in r.metrics.items()
                  if math.isfinite(g) and math.isfinite(b)}
        worst = max(finite, key=finite.get, default=None)
        graph, batch = r.metrics.get(worst, (float("nan"), float("nan")))
        lines.append(f"| {r.label} | {worst_state[0]} {worst_state[1]:.3g} | {worst or '—'} | "
                     f"{graph:.9g} | {batch:.9g} | {'yes' if r.agrees else 'NO: ' + r.reason} |")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    return path
