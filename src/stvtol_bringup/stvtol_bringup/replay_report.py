"""The report of a ``stvtol-sim replay`` (:mod:`stvtol_bringup.replay`), read back from the bags
with the analysis' own reader (:mod:`stvtol_analysis.bag_reader`), not from the replay's memory.

* **Reproduction**: a replayed observer whose parameters are the run's own is compared payload
  by payload (raw CDR, in stamp order) with the recorded ``/stvtol/observer/*``; a run recorded
  one process per node is matched on content (decoded and re-encoded), as DDS pads samples
  that cross processes differently.
* **Against the ground truth** (a simulated run: ``/stvtol/ground_truth/*`` recorded):
  estimation RMSE of θ̂ [rad], q̂ [rad/s], ẑ [m], ŵ [m/s], d̂_q [rad/s²], d̂_w [m/s²] and the
  mean 1 s sliding-window RMSE of d̂ (:func:`stvtol_analysis.metrics.run_metrics`, every
  sample from t = 0), for each replayed observer and the recorded one.
* **Against each other** (always; the only scoring of a real flight): the output error
  e = y − x̂₁ of θ [rad] and z [m] at each odometry sample's stamp — with mocap latency ℓ ≥ 1
  the estimate of that instant has not yet been corrected by that sample, so e is a one-step
  prediction error (an innovation): mean, standard deviation, RMS and lag-1 autocorrelation
  (white ≈ 0) — and the disturbance estimates side by side: mean and standard deviation of
  d̂_q, d̂_w per observer, RMS difference and correlation per pair.

Files: ``report.md``, ``metrics.yaml`` (the same numbers), ``summary.txt`` (what the command
prints).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from stvtol_analysis.align import hold_align
from stvtol_analysis.bag_reader import (
    GROUND_TRUTH,
    OBSERVER_DISTURBANCE,
    OBSERVER_STATE,
    Series,
    load_run,
    read_series,
)
from stvtol_analysis.metrics import rmse, run_metrics, wrap_angle
from stvtol_analysis.signals import build_signals
from stvtol_bringup.replay import (
    ODOM,
    OUTPUTS,
    ReplayInputs,
    ReplayObserver,
    ReplayResult,
    cdr_stamp_ns,
)
from stvtol_common.frames import quaternion_to_pitch

Array = NDArray[np.float64]
_TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
#: Ground-truth metrics in the report: key of run_metrics → column heading.
TRUTH_COLUMNS = {
    "est_theta": "θ̂ [rad]", "est_q": "q̂ [rad/s]", "est_Z": "ẑ [m]", "est_w": "ŵ [m/s]",
    "est_d_q": "d̂_q [rad/s²]", "est_d_w": "d̂_w [m/s²]",
    "swrmse_d_q": "sw-RMSE d̂_q", "swrmse_d_w": "sw-RMSE d̂_w",
}
#: Parameters that may differ from the run's without making a replay a different observer.
INCIDENTAL = frozenset({"expected_readers", "lockstep", "use_sim_time"})


def _number(value: float) -> float | None:
    return None if not math.isfinite(value) else float(value)


def _fmt(value: float | None) -> str:
    return "—" if value is None or not math.isfinite(value) else f"{value:.4g}"


def _raw_payloads(bag: Path, topic: str) -> list[tuple[int, bytes]]:
    """(header stamp [ns], CDR) of every message on ``topic``, in stamp order."""
    with Reader(bag) as reader:
        wanted = [c for c in reader.connections if c.topic == topic]
        messages = [(cdr_stamp_ns(bytes(raw)), bytes(raw))
                    for _, _, raw in reader.messages(connections=wanted)] if wanted else []
    return sorted(messages, key=lambda item: item[0])


def _canonical(data: bytes, msgtype: str) -> bytes:
    """``data`` decoded and re-encoded (rosbags): without the trailing alignment bytes that
    Fast DDS adds, or not, depending on the transport (a sample that crossed processes can
    carry up to 3 more zero bytes than one delivered inside a process)."""
    return bytes(_TYPESTORE.serialize_cdr(_TYPESTORE.deserialize_cdr(data, msgtype), msgtype))


def reproduction(source_bag: Path, replay_bag: Path, observer: ReplayObserver,
                 period_ns: int) -> dict[str, Any]:
    """Per output: recorded and replayed message counts, byte-identical payloads, payloads
    equal once canonical (:func:`_canonical`), the first tick whose content differs (None when
    all agree)."""
    result: dict[str, Any] = {}
    for output, (recorded_topic, msgtype) in OUTPUTS.items():
        recorded = _raw_payloads(source_bag, recorded_topic)
        replayed = _raw_payloads(replay_bag, observer.topic(output))
        pairs = list(zip(recorded, replayed, strict=False))
        same = sum(a == b for a, b in pairs)
        equal = [a == b or (a[0] == b[0] and _canonical(a[1], msgtype)
                            == _canonical(b[1], msgtype)) for a, b in pairs]
        first = next((min(a[0], b[0]) // period_ns for (a, b), ok in zip(pairs, equal,
                                                                         strict=True)
                      if not ok), None)
        if first is None and len(recorded) != len(replayed):
            common = min(len(recorded), len(replayed))
            longer = recorded if len(recorded) > len(replayed) else replayed
            first = longer[common][0] // period_ns
        result[output] = {"recorded": len(recorded), "replayed": len(replayed),
                          "identical": same, "same_content": sum(equal),
                          "first_difference_tick": first}
    return result


def same_parameters(observer: ReplayObserver, source: Mapping[str, Any]) -> bool:
    """True when ``observer`` runs with the recorded observer's parameters (unset ones at the
    node's defaults; :data:`INCIDENTAL` ones aside) and the run was lockstep."""
    from stvtol_control.observer_node import PARAMETERS

    defaults = {spec.name: spec.default for spec in PARAMETERS}

    def effective(parameters: Mapping[str, Any]) -> dict[str, Any]:
        merged = {**defaults, **parameters}
        return {k: v for k, v in merged.items() if k not in INCIDENTAL}

    return (effective(observer.parameters) == effective(source)
            and bool(source.get("lockstep", True)))


def _autocorrelation(e: Array) -> float:
    e = e[np.isfinite(e)]
    if e.size < 3 or np.std(e) == 0.0:
        return float("nan")
    centred = e - e.mean()
    return float(np.dot(centred[:-1], centred[1:]) / np.dot(centred, centred))


def innovation_stats(measured: Series, state: Series) -> dict[str, dict[str, float | None]]:
    """Output error y − x̂₁ of θ [rad] and z [m] at each odometry stamp (module docstring)."""
    theta_hat = hold_align(measured.stamps, state.stamps,
                           quaternion_to_pitch(state.fields["orientation"]), 0)
    z_hat = hold_align(measured.stamps, state.stamps, state.fields["position"][:, 2], 0)
    theta = quaternion_to_pitch(measured.fields["orientation"])
    errors = {"theta": wrap_angle(theta - theta_hat),
              "z": measured.fields["position"][:, 2] - z_hat}
    out = {}
    for key, e in errors.items():
        finite = e[np.isfinite(e)]
        out[key] = {"n": int(finite.size),
                    "mean": _number(float(np.mean(finite))) if finite.size else None,
                    "std": _number(float(np.std(finite))) if finite.size else None,
                    "rms": _number(rmse(finite)),
                    "lag1_autocorrelation": _number(_autocorrelation(e))}
    return out


def _disturbances(series: Series) -> dict[str, Array]:
    return {"d_q": series.fields["angular"][:, 1], "d_w": series.fields["linear"][:, 2]}


def disturbance_comparison(estimates: Mapping[str, tuple[Series, Series]]) -> dict[str, Any]:
    """Per observer mean/std of d̂_q [rad/s²], d̂_w [m/s²]; per pair RMS difference and
    correlation on the common stamps."""
    single = {}
    for label, (_, disturbance) in estimates.items():
        values = _disturbances(disturbance)
        single[label] = {key: {"mean": _number(float(np.nanmean(v))),
                               "std": _number(float(np.nanstd(v)))}
                         for key, v in values.items()}
    pairs = {}
    for a, b in itertools.combinations(estimates, 2):
        da, db = estimates[a][1], estimates[b][1]
        entry = {}
        for key in ("d_q", "d_w"):
            va = _disturbances(da)[key]
            vb = hold_align(da.stamps, db.stamps, _disturbances(db)[key], 0)
            finite = np.isfinite(va) & np.isfinite(vb)
            corr = (float(np.corrcoef(va[finite], vb[finite])[0, 1])
                    if finite.sum() > 2 and np.std(va[finite]) > 0 and np.std(vb[finite]) > 0
                    else float("nan"))
            entry[key] = {"rms_difference": _number(rmse(va[finite] - vb[finite])),
                          "correlation": _number(corr)}
        pairs[f"{a} vs {b}"] = entry
    return {"per_observer": single, "pairs": pairs}


def truth_metrics(source_bag: Path, estimates: Mapping[str, tuple[Series, Series]]
                  ) -> dict[str, dict[str, float | None]]:
    """Ground-truth estimation metrics per observer (:data:`TRUTH_COLUMNS`)."""
    streams = load_run(source_bag)
    out = {}
    for label, (state, disturbance) in estimates.items():
        series = dict(streams.series)
        series[OBSERVER_STATE], series[OBSERVER_DISTURBANCE] = state, disturbance
        metrics = run_metrics(build_signals(replace(streams, series=series)))
        out[label] = {key: _number(metrics[key]) for key in TRUTH_COLUMNS}
    return out


def _has_ground_truth(bag: Path) -> bool:
    with Reader(bag) as reader:
        return any(c.topic == GROUND_TRUTH and c.msgcount for c in reader.connections)


def write_report(directory: Path, source_bag: Path, inputs: ReplayInputs,
                 observers: Sequence[ReplayObserver], source_parameters: Mapping[str, Any],
                 result: ReplayResult) -> Path:
    """Score the replay in ``directory`` (its ``bag/``) against ``source_bag``; writes
    ``report.md``, ``metrics.yaml`` and ``summary.txt``; returns the report's path."""
    replay_bag = directory / "bag"
    replayed = read_series(replay_bag, {o.topic(k): OUTPUTS[k][1] for o in observers
                                        for k in ("state", "disturbance")})
    recorded = read_series(source_bag, {ODOM: "nav_msgs/msg/Odometry",
                                        OBSERVER_STATE: OUTPUTS["state"][1],
                                        OBSERVER_DISTURBANCE: OUTPUTS["disturbance"][1]})
    estimates: dict[str, tuple[Series, Series]] = {}
    for o in observers:
        estimates[o.label] = (replayed[o.topic("state")], replayed[o.topic("disturbance")])
    recorded_label = f"recorded ({source_parameters.get('kind', '?')})"
    if OBSERVER_STATE in recorded and OBSERVER_DISTURBANCE in recorded:
        estimates[recorded_label] = (recorded[OBSERVER_STATE], recorded[OBSERVER_DISTURBANCE])
    checks = {o.label: reproduction(source_bag, replay_bag, o, inputs.period_ns)
              for o in observers if same_parameters(o, source_parameters)}
    truth = truth_metrics(source_bag, estimates) if _has_ground_truth(source_bag) else None
    innovations = {label: innovation_stats(recorded[ODOM], state)
                   for label, (state, _) in estimates.items()}
    disturbances = disturbance_comparison(estimates)
    sim_s = inputs.ticks * inputs.period_ns / 1e9
    metrics = {
        "source_bag": str(source_bag),
        "source_mode": "lockstep" if source_parameters.get("lockstep", True) else "realtime",
        "ticks": inputs.ticks, "sim_time_s": sim_s,
        "wall_time_s": round(result.wall_time_s, 3),
        "observers": {o.label: {"kind": o.kind, "omega_o": o.parameters.get("omega_o", 20.0)}
                      for o in observers},
        "reproduction": checks, "ground_truth": truth, "innovation": innovations,
        "disturbance": disturbances,
    }
    (directory / "metrics.yaml").write_text(yaml.safe_dump(metrics, sort_keys=False,
                                                           allow_unicode=True))
    lines = _markdown(metrics)
    path = directory / "report.md"
    path.write_text("\n".join(lines) + "\n")
    (directory / "summary.txt").write_text(_summary(metrics, truth))
    return path


def _reproduced(check: Mapping[str, Any]) -> bool:
    """Every output's content reproduced (byte for byte, or but for transport padding)."""
    return all(v["first_difference_tick"] is None and v["recorded"] == v["replayed"]
               for v in check.values())


def _byte_identical(check: Mapping[str, Any]) -> bool:
    return _reproduced(check) and all(v["identical"] == v["recorded"] for v in check.values())


def _verdict(check: Mapping[str, Any]) -> str:
    if _byte_identical(check):
        return "reproduced exactly (byte-identical CDR)"
    if _reproduced(check):
        return ("reproduced (identical content; the recorded CDR carries the trailing alignment "
                "bytes of a run recorded across processes)")
    return "**differs**"


def _markdown(m: Mapping[str, Any]) -> list[str]:
    rtf = m["sim_time_s"] / max(m["wall_time_s"], 1e-9)
    lines = [f"# Replay of `{m['source_bag']}`", "",
             f"{m['ticks']} ticks ({m['sim_time_s']:g} s of sim time) replayed in lockstep "
             f"into {len(m['observers'])} observer(s) in {m['wall_time_s']:.1f} s of wall time "
             f"(real-time factor {rtf:.2f}). Estimates: `bag/` (`/replay/<label>/observer/*`); "
             "parameters: `params/`.", "",
             "| observer | kind | ω_o [rad/s] |", "|---|---|---|"]
    lines += [f"| {label} | {o['kind']} | {o['omega_o']:g} |"
              for label, o in m["observers"].items()]
    lines += ["", "## Reproduction of the recorded observer", ""]
    if m["source_mode"] == "realtime":
        lines.append("The run was recorded in real time: its observer took whichever samples "
                     "had arrived, so a lockstep replay is not expected to reproduce it.")
    elif not m["reproduction"]:
        lines.append("No replayed observer has the recorded observer's parameters.")
    for label, check in m["reproduction"].items():
        lines.append(f"`{label}` (the run's own parameters): {_verdict(check)}.")
        lines += ["", "| topic | recorded | replayed | byte-identical | same content | "
                  "first differing tick |", "|---|---|---|---|---|---|"]
        for output, v in check.items():
            first = v["first_difference_tick"]
            lines.append(f"| /stvtol/observer/{output} | {v['recorded']} | {v['replayed']} | "
                         f"{v['identical']} | {v['same_content']} | "
                         f"{'—' if first is None else first} |")
        lines.append("")
    lines += ["", "## Against the ground truth", ""]
    if m["ground_truth"] is None:
        lines.append("The bag has no `/stvtol/ground_truth/*` (a real flight): the observers "
                     "are compared with each other only (below).")
    else:
        lines += ["Estimation RMSE over the whole run (t ≥ 0), lower is better.", "",
                  "| observer | " + " | ".join(TRUTH_COLUMNS.values()) + " |",
                  "|---|" + "---|" * len(TRUTH_COLUMNS)]
        lines += [f"| {label} | " + " | ".join(_fmt(row[k]) for k in TRUTH_COLUMNS) + " |"
                  for label, row in m["ground_truth"].items()]
    lines += ["", "## Against each other", "",
              "Output error e = y − x̂₁ at each odometry sample's stamp (a one-step prediction "
              "error when the mocap latency is ≥ 1 tick); lag-1 autocorrelation ≈ 0 for a white "
              "innovation.", "",
              "| observer | θ mean [rad] | θ std | θ RMS | θ lag-1 | z mean [m] | z std | z RMS "
              "| z lag-1 |", "|---|---|---|---|---|---|---|---|---|"]
    for label, stats in m["innovation"].items():
        cells = [_fmt(stats[c][k]) for c in ("theta", "z")
                 for k in ("mean", "std", "rms", "lag1_autocorrelation")]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines += ["", "Disturbance estimates side by side:", "",
              "| observer | d̂_q mean [rad/s²] | d̂_q std | d̂_w mean [m/s²] | d̂_w std |",
              "|---|---|---|---|---|"]
    for label, row in m["disturbance"]["per_observer"].items():
        lines.append(f"| {label} | {_fmt(row['d_q']['mean'])} | {_fmt(row['d_q']['std'])} | "
                     f"{_fmt(row['d_w']['mean'])} | {_fmt(row['d_w']['std'])} |")
    if m["disturbance"]["pairs"]:
        lines += ["", "| pair | d̂_q RMS difference [rad/s²] | d̂_q correlation | "
                  "d̂_w RMS difference [m/s²] | d̂_w correlation |", "|---|---|---|---|---|"]
        for pair, row in m["disturbance"]["pairs"].items():
            lines.append(f"| {pair} | {_fmt(row['d_q']['rms_difference'])} | "
                         f"{_fmt(row['d_q']['correlation'])} | "
                         f"{_fmt(row['d_w']['rms_difference'])} | "
                         f"{_fmt(row['d_w']['correlation'])} |")
    return lines


def _summary(m: Mapping[str, Any], truth: Mapping[str, Any] | None) -> str:
    lines = [f"replay: {m['ticks']} ticks into {', '.join(m['observers'])} "
             f"(wall {m['wall_time_s']:.1f} s)"]
    for label, check in m["reproduction"].items():
        verdict = ("reproduced exactly" if _byte_identical(check) else
                   "reproduced (but for transport padding)" if _reproduced(check)
                   else "NOT reproduced")
        lines.append(f"  {label}: the run's own observer {verdict}")
    for label, stats in m["innovation"].items():
        row = (truth or {}).get(label)
        scored = (f"θ̂ RMSE {_fmt(row['est_theta'])} rad, ẑ {_fmt(row['est_Z'])} m, "
                  f"d̂_q {_fmt(row['est_d_q'])} rad/s², d̂_w {_fmt(row['est_d_w'])} m/s²; "
                  if row else "")
        lines.append(f"  {label}: {scored}innovation RMS θ {_fmt(stats['theta']['rms'])} rad, "
                     f"z {_fmt(stats['z']['rms'])} m")
    return "\n".join(lines) + "\n"
