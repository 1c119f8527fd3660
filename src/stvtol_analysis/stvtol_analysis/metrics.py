"""Metrics of docs/design.md §9 on aligned signals (pure numpy/scipy, batch-free per run).

* RMSE of an error series e_k over its finite samples: √(mean e_k²); angle errors are wrapped
  to (−π, π] first.
* Sliding-window RMSE (trailing window of W samples): s_k = √((1/W) Σ_{j=k−W+1..k} e_j²),
  defined for k ≥ W−1; its scalar summary is the mean of s_k (the paper's "moving-average RMSE").
* Hover, with e(t) = ‖p(t) − p_target‖ [m]: total error ∫e dt (trapezoidal rule) [m·s], RMSE
  √(mean e_k²) [m], maximum deviation max e_k [m].
* Lateral (6-DOF): RMSE of φ, ψ (wrapped) and Y against their references (``track_phi``,
  ``track_psi``, ``track_Y``) and the largest |Y − Y_r| (``lateral_max_Y``) [rad, m].
* Percentage reduction of a candidate against a baseline: 100·(b − c)/b.
* Spread over seeds: mean and sample standard deviation (ddof = 1; NaN for a single run).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import trapezoid

from stvtol_analysis.signals import DISTURBANCES, LATERAL, STATES, RunSignals

ANGLES = frozenset({"theta", "phi", "psi"})


def wrap_angle(angle: ArrayLike) -> NDArray[np.float64]:
    """Angle(s) wrapped to (−π, π] [rad]."""
    a = np.asarray(angle, dtype=float)
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def rmse(error: ArrayLike) -> float:
    """√(mean e²) over the finite samples; NaN when there are none."""
    e = np.asarray(error, dtype=float)
    e = e[np.isfinite(e)]
    return float(np.sqrt(np.mean(e * e))) if e.size else float("nan")


def sliding_rmse(error: ArrayLike, window: int) -> NDArray[np.float64]:
    """Trailing-window RMSE s_k for k = W−1 … N−1 (length N−W+1; empty if N < W)."""
    if window < 1:
        raise ValueError(f"window must be ≥ 1 sample, got {window}")
    e = np.asarray(error, dtype=float)
    if e.size < window:
        return np.empty(0)
    windows = np.lib.stride_tricks.sliding_window_view(e * e, window)
    return np.sqrt(windows.mean(axis=-1))


def hover_metrics(t: ArrayLike, distance: ArrayLike) -> dict[str, float]:
    """Total error ∫e dt [m·s], RMSE [m] and maximum deviation [m] of e(t) over finite samples."""
    t = np.asarray(t, dtype=float)
    e = np.asarray(distance, dtype=float)
    valid = np.isfinite(e) & np.isfinite(t)
    if valid.sum() < 2:
        nan = float("nan")
        return {"hover_total": nan, "hover_rmse": nan, "hover_max": nan}
    return {
        "hover_total": float(trapezoid(e[valid], t[valid])),
        "hover_rmse": rmse(e[valid]),
        "hover_max": float(np.max(e[valid])),
    }


def percent_reduction(baseline: float, candidate: float) -> float:
    """100·(baseline − candidate)/baseline [%]; NaN when the baseline is 0 or not finite."""
    if not np.isfinite(baseline) or baseline == 0.0 or not np.isfinite(candidate):
        return float("nan")
    return 100.0 * (baseline - candidate) / baseline


def change_words(baseline: float, candidate: float) -> str:
    """The change of a lower-is-better error from ``baseline`` to ``candidate`` in words:
    "+99.6 % (worse)", "−33.0 % (better)", "—" when it is undefined."""
    reduction = percent_reduction(baseline, candidate)
    if not np.isfinite(reduction):
        return "—"
    change = -reduction + 0.0  # no "−0.0"
    verdict = "better" if change < 0 else "worse" if change > 0 else "same"
    return f"{change:+.1f} % ({verdict})".replace("-", "−")


def mean_spread(values: ArrayLike) -> tuple[float, float, int]:
    """(mean, sample std with ddof = 1, n) of the finite values."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return float("nan"), float("nan"), 0
    std = float(np.std(v, ddof=1)) if v.size > 1 else float("nan")
    return float(np.mean(v)), std, int(v.size)


def _error(a: NDArray[np.float64], b: NDArray[np.float64], key: str) -> NDArray[np.float64]:
    difference = a - b
    return wrap_angle(difference) if key in ANGLES else difference


def window_samples(t: NDArray[np.float64], window_s: float) -> int:
    """Samples in a window of ``window_s`` seconds at the median sample period (≥ 1)."""
    if t.size < 2:
        return 1
    return max(1, round(window_s / float(np.median(np.diff(t)))))


def run_metrics(signals: RunSignals, t_start_s: float = 0.0, window_s: float = 1.0) -> dict:
    """Every scalar metric of one run (NaN where the bag lacks the needed topic).

    Keys: ``track_<S>`` (S in X, u, theta, q, Z, w), ``est_<S>`` and ``est_<d>`` (d in d_u,
    d_q, d_w), ``swrmse_<d>`` (mean sliding-window RMSE), ``hover_total/rmse/max``. Samples
    with t < ``t_start_s`` are excluded (transient).
    """
    keep = signals.t >= t_start_s
    t = signals.t[keep]
    out: dict[str, float] = {}
    for key in STATES:
        out[f"track_{key}"] = rmse(
            _error(signals.truth[key][keep], signals.reference[key][keep], key))
        if signals.estimate:
            out[f"est_{key}"] = rmse(
                _error(signals.estimate[key][keep], signals.truth[key][keep], key))
        else:
            out[f"est_{key}"] = float("nan")
    window = window_samples(t, window_s)
    for key in DISTURBANCES:
        if signals.estimated_disturbance and signals.true_disturbance:
            error = (signals.estimated_disturbance[key][keep]
                     - signals.true_disturbance[key][keep])
            out[f"est_{key}"] = rmse(error)
            sliding = sliding_rmse(error, window)
            finite = sliding[np.isfinite(sliding)]
            out[f"swrmse_{key}"] = float(np.mean(finite)) if finite.size else float("nan")
        else:
            out[f"est_{key}"] = out[f"swrmse_{key}"] = float("nan")
    for key in LATERAL:
        if signals.lateral_truth and signals.lateral_reference:
            out[f"track_{key}"] = rmse(_error(signals.lateral_truth[key][keep],
                                              signals.lateral_reference[key][keep], key))
        else:
            out[f"track_{key}"] = float("nan")
    if signals.lateral_truth and signals.lateral_reference:
        offset = np.abs(signals.lateral_truth["Y"][keep] - signals.lateral_reference["Y"][keep])
        finite = offset[np.isfinite(offset)]
        out["lateral_max_Y"] = float(np.max(finite)) if finite.size else float("nan")
    else:
        out["lateral_max_Y"] = float("nan")
    if signals.target is not None and signals.position is not None:
        distance = np.linalg.norm(signals.position[keep] - signals.target[keep], axis=1)
        out.update(hover_metrics(t, distance))
    else:
        out.update(hover_metrics(t, np.full(t.shape, np.nan)))
    return out
