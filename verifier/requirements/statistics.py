"""Statistics of a campaign: the pass probability with its Clopper-Pearson interval, margin
percentiles, and the sensitivity ranking of the varied values.

- The interval is the exact (Clopper-Pearson) two-sided interval of a binomial proportion,
  from ``scipy.stats.binomtest``: conservative for every n and also for 0 or n passes, where
  normal approximations fail. A file passes when its lower bound is at least the required
  pass probability.
- Sensitivity is Spearman's rank correlation of each varied value with the margin
  (``scipy.stats.spearmanr``). It works on the samples of any sampler (random, Latin
  hypercube, Sobol) and any distribution, with no extra runs, and catches any monotone
  influence; variance-based Sobol indices (SALib) would need a Saltelli design of
  N (2d + 2) runs of their own. A run that failed without a margin (the robot fell) ranks
  below every measured margin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

#: margin percentiles reported (min is 0)
PERCENTILES = (0.0, 1.0, 5.0, 50.0)


@dataclass(frozen=True)
class Interval:
    estimate: float
    low: float
    high: float
    confidence: float

    def to_dict(self) -> dict:
        """The record as ``results.json`` holds it."""
        est = self.estimate if math.isfinite(self.estimate) else None   # no samples
        return {"estimate": est, "low": self.low, "high": self.high,
                "confidence": self.confidence}


def clopper_pearson(passed: int, n: int, confidence: float) -> Interval:
    """Two-sided exact interval of the pass probability from ``passed`` of ``n``."""
    if n <= 0:
        return Interval(math.nan, 0.0, 1.0, confidence)
    ci = stats.binomtest(passed, n).proportion_ci(confidence_level=confidence, method="exact")
    return Interval(passed / n, float(ci.low), float(ci.high), confidence)


def margin_percentiles(margins: list[float | None]) -> dict[str, float | None]:
    """min, p1, p5, p50 of the margins (each an observed margin: the 'lower' order
    statistic); a failure without a margin counts as -inf, and a percentile that falls on
    one is None."""
    if not margins:
        return {_name(p): None for p in PERCENTILES}
    x = np.array([-math.inf if m is None else float(m) for m in margins])
    out = {}
    for p in PERCENTILES:
        v = float(np.percentile(x, p, method="lower"))
        out[_name(p)] = v if math.isfinite(v) else None
    return out


def _name(p: float) -> str:
    return "min" if p == 0 else f"p{p:g}"


def rank_correlations(columns: dict[str, np.ndarray], margins: list[float | None]
                      ) -> list[tuple[str, float]]:
    """``[(path, rho)]`` sorted by |rho|, largest first; a constant column or margin has
    no correlation (0)."""
    y = np.array([-math.inf if m is None else float(m) for m in margins])
    out = []
    for path, col in columns.items():
        col = np.asarray(col, float)
        rho = 0.0
        if len(y) >= 3 and np.ptp(col) > 0 and len(np.unique(y)) > 1:
            # rank first: spearmanr refuses infinities, which rank fine
            r = stats.spearmanr(stats.rankdata(col), stats.rankdata(y)).statistic
            rho = 0.0 if not np.isfinite(r) else float(r)
        out.append((path, rho))
    out.sort(key=lambda item: (-abs(item[1]), item[0]))
    return out
