"""Statistics of a campaign table: mean, spread, 95 % confidence intervals, paired differences.

* Summary of n finite values: mean, sample standard deviation s (ddof = 1), and the 95 % CI of
  the mean from Student's t: mean ± t₀.₉₇₅,ₙ₋₁ · s/√n (``scipy.stats.t``); n = 1 gives no CI.
* Paired comparison of configuration A against baseline B on their common seeds (runs that are
  ``ok`` in both): per-seed differences dᵢ = Aᵢ − Bᵢ, their mean with its t-interval, the
  relative change 100·mean(d)/mean(B) [%] with the same interval scaled, and the two-sided
  Wilcoxon signed-rank p-value (``scipy.stats.wilcoxon``; NaN below 2 non-zero pairs).
  Pairing removes the seed-to-seed spread of the disturbance, so the interval on the
  difference is much narrower than the two separate intervals suggest.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

CONFIDENCE = 0.95


@dataclass(frozen=True)
class Summary:
    """Mean, sample std, 95 % CI of the mean [low, high], count (units of the metric)."""

    mean: float
    std: float
    low: float
    high: float
    n: int


@dataclass(frozen=True)
class Paired:
    """A − B on common seeds: mean difference with its 95 % CI, relative change [%] and CI,
    Wilcoxon p-value, number of pairs."""

    mean: float
    low: float
    high: float
    percent: float
    percent_low: float
    percent_high: float
    p_value: float
    n: int

    @property
    def verdict(self) -> str:
        """A against B on an error metric (lower is better), by docs/reproduction.md §1's rule:
        "better" when the whole 95 % CI of the difference lies below 0, "worse" when above,
        "not distinguishable" otherwise (also when there is no interval)."""
        if self.high < 0.0:
            return "better"
        if self.low > 0.0:
            return "worse"
        return "not distinguishable"


def _t_halfwidth(std: float, n: int) -> float:
    if n < 2 or not math.isfinite(std):
        return float("nan")
    return float(stats.t.ppf(0.5 + CONFIDENCE / 2.0, n - 1) * std / math.sqrt(n))


def summarize(values: Sequence[float]) -> Summary:
    """Summary of the finite values (NaN fields when there are none)."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        nan = float("nan")
        return Summary(nan, nan, nan, nan, 0)
    mean = float(np.mean(v))
    std = float(np.std(v, ddof=1)) if v.size > 1 else float("nan")
    half = _t_halfwidth(std, int(v.size))
    return Summary(mean, std, mean - half, mean + half, int(v.size))


def paired(candidate: dict[int, float], baseline: dict[int, float]) -> Paired:
    """Paired comparison of ``candidate`` against ``baseline`` (seed → metric value)."""
    seeds = sorted(s for s in set(candidate) & set(baseline)
                   if math.isfinite(candidate[s]) and math.isfinite(baseline[s]))
    a = np.array([candidate[s] for s in seeds])
    b = np.array([baseline[s] for s in seeds])
    nan = float("nan")
    if a.size == 0:
        return Paired(nan, nan, nan, nan, nan, nan, nan, 0)
    d = a - b
    mean = float(np.mean(d))
    std = float(np.std(d, ddof=1)) if d.size > 1 else nan
    half = _t_halfwidth(std, int(d.size))
    base = float(np.mean(b))
    scale = 100.0 / base if base != 0.0 else nan
    p_value = nan
    if np.count_nonzero(d) >= 2:
        p_value = float(stats.wilcoxon(a, b).pvalue)
    return Paired(mean, mean - half, mean + half, mean * scale, (mean - half) * scale,
                  (mean + half) * scale, p_value, int(d.size))
