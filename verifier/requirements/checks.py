"""Check operators with robust (quantitative) semantics, on sampled SI arrays.

Every operator works on SI numpy arrays and returns a :class:`CheckResult`: the verdict,
a *margin* (how far the signal is from violating the requirement, in the SI unit of the
quantity that defines it; negative means violated by that much), the time of the worst
sample, and arrays for plotting (signal, reference and the acceptance tube).

The operators are those of the registry (:mod:`verifier.requirements.operators`, one
module each, with its definition); this module gathers their array functions under one
name, e.g. ``checks.always(t, y, below=2.0)``. The signals are taken as sampled data: ``y``
is judged at its own sample times, a reference is the linear interpolation of its samples
(that is what a sampled log holds; between samples nothing else is known).
"""

from __future__ import annotations

from .operators import OPERATORS
from .operators.base import CheckResult, bound_robustness
from .operators.extrema import range_extrema

for _op in OPERATORS.values():
    globals().update(_op.array_api())


class RangeExtrema:
    """``RangeExtrema(v).query(lo, hi)``: :func:`range_extrema` of ``v`` (kept for callers
    that query one signal several times)."""

    def __init__(self, values):
        import numpy as np
        self.values = np.asarray(values, dtype=float)
        self.n = len(self.values)

    def query(self, lo, hi):
        """Minimum and maximum of ``values[lo:hi]`` for each pair."""
        return range_extrema(self.values, lo, hi)


__all__ = ["CheckResult", "bound_robustness", "range_extrema", "RangeExtrema",
           *[name for op in OPERATORS.values() for name in op.array_api()]]
