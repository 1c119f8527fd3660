"""The campaign report: Markdown tables and PNG figures from the per-run table.

``report.md`` holds: run counts and failures (with reasons); per configuration and metric the
mean, standard deviation, 95 % CI and n (:mod:`stvtol_campaign.stats`); paired comparisons on
common seeds — SSMC vs PID (same scenario, observer and grid values) and SCFO vs LESO vs LESOF
(same controller, scenario and grid values) — as differences with 95 % CIs, relative changes
and Wilcoxon p-values; and the figures: the distribution of each report metric per
configuration (``dist_<metric>.png``) and, for every grid parameter with several values, the
metric means with their CIs against it (``vs_<parameter>.png``). Only ``ok`` runs enter the
statistics; runs that diverged, hit the wind wall or failed are counted (overall and per
configuration, in words) and listed with their reasons.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from stvtol_analysis.figures import label_colours  # noqa: E402
from stvtol_campaign.shards import (  # noqa: E402
    STATUS_DIVERGED,
    STATUS_FAILED,
    STATUS_OK,
    STATUS_WALL,
)
from stvtol_campaign.stats import Paired, Summary, paired, summarize  # noqa: E402

#: The paper's orderings as (candidate, baseline) pairs (docs/design.md §10).
CONTROLLER_PAIRS = (("ssmc", "pid"),)
OBSERVER_PAIRS = (("scfo", "leso"), ("scfo", "lesof"), ("lesof", "leso"))
UNITS = {"X": "m", "u": "m/s", "theta": "rad", "q": "rad/s", "Z": "m", "w": "m/s",
         "d_u": "m/s²", "d_q": "rad/s²", "d_w": "m/s²"}


def metric_unit(metric: str) -> str:
    """Unit of a metric column (hover_total m·s, hover_* m, others from the state)."""
    if metric == "hover_total":
        return "m·s"
    if metric.startswith("hover_"):
        return "m"
    return UNITS.get(metric.split("_", 1)[1], "")


def _fmt(value: float, digits: int = 4) -> str:
    return "—" if not math.isfinite(value) else f"{value:.{digits}g}"


def _key(row: dict[str, Any], grid: Sequence[str], drop: str | None = None) -> tuple:
    parts = [row["scenario"], row["controller"], row["observer"],
             *(row[g] for g in grid)]
    if drop == "controller":
        parts[1] = "*"
    if drop == "observer":
        parts[2] = "*"
    return tuple(parts)


def _label(key: tuple, grid: Sequence[str]) -> str:
    scenario, controller, observer, *values = key
    extra = " ".join(f"{g}={v:g}" for g, v in zip(grid, values, strict=True))
    return f"{scenario} {controller}/{observer}" + (f" {extra}" if extra else "")


def method_label(key: tuple, groups: dict[tuple, Any]) -> str:
    """The configuration's name in the study's terms, for its colour (the same in every figure,
    ``stvtol_analysis.figures.KNOWN_COLOURS``): the observer (SCFO, LESOF, LESO) when the
    campaign compares observers, else the law (SSMC, PID)."""
    _, controller, observer, *_ = key
    if len({k[2] for k in groups}) > 1:
        return str(observer).upper()
    return str(controller).upper()


def group_rows(rows: Sequence[dict[str, Any]], grid: Sequence[str]) -> dict[tuple, list[dict]]:
    """Rows by configuration key (scenario, controller, observer, grid values), file order."""
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for row in sorted(rows, key=lambda r: (r["configuration"], r["seed"])):
        groups[_key(row, grid)].append(row)
    return dict(groups)


def summaries(rows: Sequence[dict[str, Any]], grid: Sequence[str],
              metrics: Sequence[str]) -> dict[tuple, dict[str, Summary]]:
    """Per configuration and metric, the summary of its ``ok`` runs."""
    return {key: {m: summarize([r[m] for r in group if r["status"] == STATUS_OK])
                  for m in metrics}
            for key, group in group_rows(rows, grid).items()}


def comparisons(rows: Sequence[dict[str, Any]], grid: Sequence[str],
                metrics: Sequence[str]) -> list[tuple[str, str, str, Paired]]:
    """(kind, context, metric, Paired) for every controller and observer pair present."""
    groups = group_rows(rows, grid)
    by_seed = {key: {r["seed"]: r for r in group if r["status"] == STATUS_OK}
               for key, group in groups.items()}
    out = []
    for pairs, index in ((CONTROLLER_PAIRS, 1), (OBSERVER_PAIRS, 2)):
        for key in groups:
            for candidate, baseline in pairs:
                if key[index] != candidate:
                    continue
                other = list(key)
                other[index] = baseline
                other = tuple(other)
                if other not in groups:
                    continue
                context = _label(tuple(p if i != index else "*" for i, p in enumerate(key)),
                                 grid)
                for metric in metrics:
                    result = paired({s: r[metric] for s, r in by_seed[key].items()},
                                    {s: r[metric] for s, r in by_seed[other].items()})
                    out.append((f"{candidate.upper()} − {baseline.upper()}", context, metric,
                                result))
    return out


def _distribution_figure(groups: dict[tuple, list[dict]], grid: Sequence[str], metric: str,
                         path: Path) -> Path:
    labels = [_label(k, grid) for k in groups]
    data = [[r[metric] for r in g if r["status"] == STATUS_OK and math.isfinite(r[metric])]
            for g in groups.values()]
    fig, ax = plt.subplots(figsize=(max(6.0, 0.9 * len(labels) + 2.0), 4.2))
    boxes = ax.boxplot([d if d else [math.nan] for d in data], showmeans=True,
                       patch_artist=True)
    methods = [method_label(k, groups) for k in groups]
    colours = label_colours(list(dict.fromkeys(methods)))
    for box, method in zip(boxes["boxes"], methods, strict=True):
        box.set_facecolor(colours[method])
        box.set_alpha(0.45)
    ax.set_xticks(range(1, len(labels) + 1), labels, rotation=30, ha="right", fontsize=7)
    ax.set_ylabel(f"{metric} [{metric_unit(metric)}]")
    ax.set_title(f"{metric} per configuration (ok runs; triangle = mean)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _parameter_figure(table: dict[tuple, dict[str, Summary]], grid: Sequence[str],
                      parameter: str, metrics: Sequence[str], path: Path) -> Path:
    index = 3 + list(grid).index(parameter)
    lines: dict[tuple, list[tuple[float, dict[str, Summary]]]] = defaultdict(list)
    for key, values in table.items():
        rest = key[:index] + key[index + 1:]
        lines[rest].append((key[index], values))
    shown = list(metrics)[:4]
    fig, axes = plt.subplots(1, len(shown), figsize=(4.2 * len(shown), 3.6), squeeze=False)
    for ax, metric in zip(axes[0], shown, strict=True):
        for rest, points in lines.items():
            points.sort(key=lambda p: p[0])
            x = [p[0] for p in points]
            s = [p[1][metric] for p in points]
            y = [v.mean for v in s]
            err = [[v.mean - v.low if math.isfinite(v.low) else 0.0 for v in s],
                   [v.high - v.mean if math.isfinite(v.high) else 0.0 for v in s]]
            others = [g for g in grid if g != parameter]
            label = f"{rest[1]}/{rest[2]}" + "".join(
                f" {g}={v:g}" for g, v in zip(others, rest[3:], strict=True))
            ax.errorbar(x, y, yerr=err, marker="o", capsize=3, label=label)
        ax.set_xlabel(parameter)
        ax.set_ylabel(f"{metric} [{metric_unit(metric)}]")
        ax.grid(alpha=0.3)
    handles, labels = axes[0][0].get_legend_handles_labels()
    if len(labels) <= 12:
        fig.legend(handles, labels, loc="upper center", ncol=min(4, len(labels)), fontsize=7)
        fig.tight_layout(rect=(0, 0, 1, 0.86))
    else:
        fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


#: Status order of the tallies.
STATUS_ORDER = (STATUS_OK, STATUS_DIVERGED, STATUS_WALL, STATUS_FAILED)


def status_counts(rows: Sequence[dict[str, Any]]) -> dict[str, int]:
    """status → number of runs, in :data:`STATUS_ORDER` (unknown statuses last, sorted)."""
    counts: dict[str, int] = defaultdict(int)
    for row in rows:
        counts[row["status"]] += 1
    order = {s: i for i, s in enumerate(STATUS_ORDER)}
    return dict(sorted(counts.items(), key=lambda kv: (order.get(kv[0], len(order)), kv[0])))


def write_report(rows: Sequence[dict[str, Any]], grid: Sequence[str], metrics: Sequence[str],
                 out: Path, title: str, description: str = "",
                 notes: Sequence[str] = ()) -> Path:
    """Write ``report.md`` and the PNG figures into ``out``; returns the Markdown path."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    groups = group_rows(rows, grid)
    table = summaries(rows, grid, metrics)
    counts = status_counts(rows)
    lines = [f"# Campaign {title}", ""]
    if description:
        lines += [description, ""]
    lines += [f"{len(rows)} runs in {len(groups)} configurations: "
              + ", ".join(f"{n} {s}" for s, n in counts.items()) + ".", ""]
    lines += [*notes, ""] if notes else []
    bad = [r for r in rows if r["status"] != STATUS_OK]
    if bad:
        statuses = [s for s in counts if s != STATUS_OK]
        lines += ["## Outcomes per configuration", "",
                  "A run that hit the wind wall (crossed the fan wall's plane) counts like a "
                  "divergence: its metrics cover the recorded part and stay out of the "
                  "statistics.", "",
                  "| configuration | ok | " + " | ".join(statuses) + " |",
                  "|---|---|" + "---|" * len(statuses)]
        for key, group in groups.items():
            per = status_counts(group)
            lines.append(f"| {_label(key, grid)} | {per.get(STATUS_OK, 0)} | "
                         + " | ".join(str(per.get(s, 0)) for s in statuses) + " |")
        lines += ["", "## Runs that did not complete (diverged, hit the wind wall, failed)", "",
                  "| configuration | seed | status | reason |", "|---|---|---|---|"]
        for row in bad[:100]:
            lines.append(f"| {_label(_key(row, grid), grid)} | {row['seed']} | {row['status']} "
                         f"| {str(row['reason']).replace('|', '/')} |")
        if len(bad) > 100:
            lines.append(f"| … {len(bad) - 100} more (runs.csv) | | | |")
        lines.append("")
    lines += ["## Per configuration (ok runs): mean ± std, [95 % CI], n", ""]
    lines += ["| configuration | " + " | ".join(f"{m} [{metric_unit(m)}]" for m in metrics)
              + " |", "|---|" + "---|" * len(metrics)]
    for key, values in table.items():
        cells = [f"{_fmt(s.mean)} ± {_fmt(s.std, 2)} [{_fmt(s.low)}, {_fmt(s.high)}] n={s.n}"
                 for s in (values[m] for m in metrics)]
        lines.append(f"| {_label(key, grid)} | " + " | ".join(cells) + " |")
    lines.append("")
    compared = comparisons(rows, grid, metrics)
    if compared:
        lines += ["## Paired comparisons on common seeds", "",
                  "Difference A − B per seed (negative: A lower, i.e. better for an error "
                  "metric), its mean with the 95 % t-interval, the same relative to B's mean, "
                  "the Wilcoxon signed-rank p-value, and the verdict for an error metric: A better "
                  "(worse) when the whole CI lies below (above) 0.", "",
                  "| A − B | context | metric | mean difference [95 % CI] | change [95 % CI] "
                  "| p | pairs | verdict |", "|---|---|---|---|---|---|---|---|"]
        for kind, context, metric, p in compared:
            lines.append(
                f"| {kind} | {context} | {metric} [{metric_unit(metric)}] | {_fmt(p.mean)} "
                f"[{_fmt(p.low)}, {_fmt(p.high)}] | {_fmt(p.percent, 3)} % "
                f"[{_fmt(p.percent_low, 3)}, {_fmt(p.percent_high, 3)}] | {_fmt(p.p_value, 2)} "
                f"| {p.n} | {p.verdict} |")
        lines.append("")
    figures = [_distribution_figure(groups, grid, m, out / f"dist_{m}.png") for m in metrics]
    for parameter in grid:
        if len({key[3 + list(grid).index(parameter)] for key in table}) > 1:
            figures.append(_parameter_figure(table, grid, parameter, metrics,
                                             out / f"vs_{parameter}.png"))
    lines += ["## Figures", ""] + [f"![{f.stem}]({f.name})" for f in figures] + [""]
    path = out / "report.md"
    path.write_text("\n".join(lines))
    return path
