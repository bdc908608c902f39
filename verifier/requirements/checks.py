"""Check operators with robust (quantitative) semantics, on sampled signals.

Every operator works on SI numpy arrays and returns a :class:`CheckResult`: the verdict,
a *margin* (how far the signal is from violating the requirement, in the SI unit of the
quantity that defines it; negative means violated by that much), the time of the worst
sample, and arrays for plotting (signal, reference and the acceptance tube).

Operators
---------
* :func:`tracks` - the paper's section II requirement "follow the setpoint within
  +/-10 cm with a time tolerance of 1 s": for every t in the window there is a
  tau in [0, lag] with |y(t) - r(t - tau)| <= tol. Margin = tol - max_t min_tau |...|.
* :func:`always` - a bound predicate holds at every sample of the window.
* :func:`never` - a forbidden region is never entered (the same, with the region negated).
* :func:`settles` / :func:`eventually` - within T the signal enters a band and stays in
  it for a hold time (or to the end of the window).
* :func:`no_event` - a Boolean signal (``plant.fallen``) never becomes true.

The signals are taken as sampled data: ``y`` is judged at its own sample times, the
reference ``r`` is the linear interpolation of its samples (that is what a sampled log
holds; between samples nothing else is known).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: tolerance on window edges: sample times are t0 + k*h in floating point
_EDGE = 1e-9


@dataclass
class CheckResult:
    """Outcome of one operator on one run (SI units).

    ``margin`` is ``None`` when no quantity makes sense (a Boolean event) or when the data
    did not cover the window. ``plot`` holds arrays for the report: ``t``, ``y`` and, where
    they apply, ``reference``, ``lower``, ``upper`` (the acceptance tube) and ``abs``.
    """

    passed: bool
    margin: float | None
    worst_time: float | None
    message: str = ""
    plot: dict = field(default_factory=dict)
    details: dict = field(default_factory=dict)


# --------------------------------------------------------------------------------------
# range minimum / maximum queries (sparse tables)


def range_extrema(values, lo, hi, *, maximum: bool = True):
    """Minimum and maximum of ``values[lo:hi]`` for many half-open index ranges at once
    (``maximum=False``: the maxima are not computed and returned as None).

    The sparse-table method, one level at a time: level k holds the extrema of every run of
    2**k samples, and the ranges whose length is in [2**k, 2**(k+1)) are answered from that
    level (the union of two overlapping runs) before it is replaced by the next. So memory
    stays linear - the signal, one level per extremum and the query arrays - instead of
    the n log n of a full table (340-440 MiB at 10**6 samples); time is O(n log n) for
    building and O(1) per range, vectorised. Empty ranges give (+inf, -inf).
    """
    v = np.asarray(values, dtype=float)
    n = len(v)
    lo = np.asarray(lo, dtype=np.int64)
    hi = np.asarray(hi, dtype=np.int64)
    length = hi - lo
    out_min = np.full(lo.shape, np.inf)
    out_max = np.full(lo.shape, -np.inf) if maximum else None
    live = length > 0
    if not n or not live.any():
        return out_min, out_max
    k = np.zeros(lo.shape, dtype=np.int64)
    # bit length - 1 of the length, exactly (integers, no float log2)
    ln = np.where(live, length, 1)
    while True:
        more = ln >= (np.int64(2) << k)
        if not more.any():
            break
        k += more
    cur_min = v.copy()
    cur_max = v.copy() if maximum else None
    for level in range(int(k[live].max()) + 1):
        span = 1 << level
        if level:
            half, m = span >> 1, n - span + 1
            np.minimum(cur_min[:m], cur_min[half:half + m], out=cur_min[:m])
            if maximum:
                np.maximum(cur_max[:m], cur_max[half:half + m], out=cur_max[:m])
        sel = np.nonzero(live & (k == level))[0]
        if len(sel):
            a, b = lo[sel], hi[sel] - span
            out_min[sel] = np.minimum(cur_min[a], cur_min[b])
            if maximum:
                out_max[sel] = np.maximum(cur_max[a], cur_max[b])
    return out_min, out_max


class RangeExtrema:
    """``RangeExtrema(v).query(lo, hi)``: :func:`range_extrema` of ``v`` (kept for callers
    that query one signal several times; nothing is precomputed, memory stays linear)."""

    def __init__(self, values: np.ndarray):
        self.values = np.asarray(values, dtype=float)
        self.n = len(self.values)

    def query(self, lo, hi):
        return range_extrema(self.values, lo, hi)


# --------------------------------------------------------------------------------------
# helpers


def _window_mask(t: np.ndarray, start: float | None, stop: float | None) -> np.ndarray:
    if start is not None and stop is not None and start > stop + _EDGE:
        raise ValueError(f"the window starts at {start:g} s, after its end at {stop:g} s")
    mask = np.ones(len(t), dtype=bool)
    if start is not None:
        mask &= t >= start - _EDGE
    if stop is not None:
        mask &= t <= stop + _EDGE
    return mask


def _as_arrays(t, y):
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.shape != y.shape or t.ndim != 1:
        raise ValueError(f"time and values must be 1-D arrays of one length, got {t.shape} "
                         f"and {y.shape}")
    if len(t) > 1 and np.any(np.diff(t) <= 0):
        raise ValueError("sample times must be strictly increasing")
    return t, y


def _uncovered(t: np.ndarray, start, stop) -> str:
    """Why the samples do not cover the window [start, stop] ("" when they do)."""
    if not len(t):
        return "there are no samples"
    if stop is not None and t[-1] < stop - _EDGE:
        return f"the data end at t = {t[-1]:.6g} s, before the window's end at {stop:g} s"
    if start is not None and t[0] > start + _EDGE:
        return f"the data begin at t = {t[0]:.6g} s, after the window's start at {start:g} s"
    return ""


def _on_partial_data(res: CheckResult, why: str) -> CheckResult:
    """A bound that holds on data not covering the window proves nothing: no verdict of
    pass and no margin (the margin on the data there is kept in ``details``). A violation
    found on them is a measured failure and keeps its margin."""
    if not why:
        return res
    res.details["partial_margin"] = res.margin
    res.message = f"{why}; on the data there: {res.message}"
    if res.passed:
        res.passed, res.margin = False, None
    return res


def _empty(name: str, start, stop) -> CheckResult:
    return CheckResult(False, None, None,
                       f"{name}: no sample of the signal in the window [{start}, {stop}] s")


# --------------------------------------------------------------------------------------
# tracks


def tracking_distance(t, y, t_ref, r, lag: float):
    """min over tau in [0, lag] of |y(t_i) - r(t_i - tau)|, for every sample i.

    ``r`` is linearly interpolated between its samples ``t_ref``. The function
    s -> r(s) on [t_i - lag, t_i] is continuous and piecewise linear, so its range is the
    interval [gmin, gmax] spanned by its values at the interval's ends and at the reference
    samples strictly inside; by the intermediate value theorem every value in between is
    attained, hence the distance is exactly max(0, gmin - y, y - gmax). The interval is
    clipped to the span of the reference (nothing is assumed about r before its first
    sample). Returns ``(d, gmin, gmax)`` arrays; +inf where the interval is empty.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    t_ref = np.asarray(t_ref, dtype=float)
    r = np.asarray(r, dtype=float)
    a = np.maximum(t - lag, t_ref[0])
    b = np.minimum(t, t_ref[-1])
    valid = b >= a - _EDGE
    b = np.maximum(a, b)
    ra = np.interp(a, t_ref, r)
    rb = np.interp(b, t_ref, r)
    lo = np.searchsorted(t_ref, a, side="right")
    hi = np.searchsorted(t_ref, b, side="left")
    inner_min, inner_max = range_extrema(r, lo, hi)
    gmin = np.minimum(np.minimum(ra, rb), inner_min)
    gmax = np.maximum(np.maximum(ra, rb), inner_max)
    d = np.maximum(0.0, np.maximum(gmin - y, y - gmax))
    d = np.where(np.isfinite(y), d, np.inf)
    d = np.where(valid, d, np.inf)
    return d, gmin, gmax


def tracks(t, y, t_ref, r, *, tolerance: float, lag: float, start: float | None = None,
           stop: float | None = None) -> CheckResult:
    """y tracks r within ``tolerance`` [SI of y] allowing a delay up to ``lag`` [s].

    Pass iff for every sample t in [start, stop] there is tau in [0, lag] with
    |y(t) - r(t - tau)| <= tolerance. Margin = tolerance - max_t min_tau |y(t) - r(t - tau)|
    (paper section II: tolerance 10 cm, lag 1 s). The worst time is the sample where the
    distance is largest. The tube plotted is [gmin - tol, gmax + tol], the set of values
    of y(t) that satisfy the requirement at t.
    """
    t, y = _as_arrays(t, y)
    t_ref, r = _as_arrays(t_ref, r)
    if tolerance < 0 or lag < 0:
        raise ValueError("tolerance and lag must be non-negative")
    mask = _window_mask(t, start, stop)
    if not mask.any():
        return _empty("tracks", start, stop)
    tw, yw = t[mask], y[mask]
    d, gmin, gmax = tracking_distance(tw, yw, t_ref, r, lag)
    i = int(np.argmax(d))
    worst = float(d[i])
    margin = tolerance - worst
    passed = bool(margin >= 0)
    msg = (f"largest distance to the lagged reference {worst:.6g} at t = {tw[i]:.4f} s "
           f"(tolerance {tolerance:.6g})")
    plot = {"t": tw, "y": yw, "reference": np.interp(tw, t_ref, r),
            "lower": gmin - tolerance, "upper": gmax + tolerance}
    return CheckResult(passed, margin, float(tw[i]), msg, plot,
                       {"max_distance": worst, "distance_at_worst": worst})


# --------------------------------------------------------------------------------------
# bound predicates: always / never


def bound_robustness(y, *, below: float | None = None, above: float | None = None,
                     target: float | None = None, band: float | None = None,
                     absolute: bool = False):
    """Signed distance of each sample to the edge of the allowed region (>= 0 inside).

    The region is ``above <= v <= below`` with v = |y| if ``absolute`` else y, or
    ``|y - target| <= band``. Returns ``(rho, v, lower, upper)`` where lower/upper are the
    region's edges in the units of v (for plots; +/-inf where unbounded).
    """
    y = np.asarray(y, dtype=float)
    if target is not None or band is not None:
        if target is None or band is None:
            raise ValueError("a band needs both 'target' and 'band'")
        v = y
        rho = band - np.abs(y - target)
        lower, upper = target - band, target + band
    else:
        if below is None and above is None:
            raise ValueError("a bound needs 'below' and/or 'above'")
        v = np.abs(y) if absolute else y
        rho = np.full(v.shape, np.inf)
        if below is not None:
            rho = np.minimum(rho, below - v)
        if above is not None:
            rho = np.minimum(rho, v - above)
        lower = -np.inf if above is None else above
        upper = np.inf if below is None else below
    rho = np.where(np.isfinite(v), rho, -np.inf)  # a NaN sample violates every bound
    return rho, v, lower, upper


def always(t, y, *, below=None, above=None, target=None, band=None, absolute=False,
           start=None, stop=None) -> CheckResult:
    """The bound holds at every sample in [start, stop].

    Margin = min over the window of the signed distance to the region's edge (in the unit
    of y): e.g. ``below: 110 rpm`` with a peak of 100 rpm gives a margin of 10 rpm.
    """
    t, y = _as_arrays(t, y)
    mask = _window_mask(t, start, stop)
    if not mask.any():
        return _empty("always", start, stop)
    tw = t[mask]
    rho, v, lower, upper = bound_robustness(y[mask], below=below, above=above, target=target,
                                            band=band, absolute=absolute)
    i = int(np.argmin(rho))
    margin = float(rho[i])
    what = "|signal|" if absolute else "signal"
    msg = f"worst {what} {v[i]:.6g} at t = {tw[i]:.4f} s"
    plot = {"t": tw, "y": v, "lower": np.full(tw.shape, lower, dtype=float),
            "upper": np.full(tw.shape, upper, dtype=float), "abs": bool(absolute)}
    res = CheckResult(bool(margin >= 0), margin, float(tw[i]), msg, plot,
                      {"worst_value": float(v[i])})
    return _on_partial_data(res, _uncovered(t, start, stop))


def never(t, y, *, above=None, below=None, absolute=False, start=None, stop=None) -> CheckResult:
    """The signal never enters the forbidden region ``v > above`` (or ``v < below``).

    Equivalent to :func:`always` with the complementary bound; a sample exactly on the
    threshold is allowed. Margin = distance of the closest sample to the region.
    """
    if (above is None) == (below is None):
        raise ValueError("never needs exactly one of 'above' or 'below'")
    if above is not None:
        return always(t, y, below=above, absolute=absolute, start=start, stop=stop)
    return always(t, y, above=below, absolute=absolute, start=start, stop=stop)


# --------------------------------------------------------------------------------------
# settles / eventually


def settles(t, y, *, within: float, hold: float | None = None, below=None, above=None,
            target=None, band=None, absolute=False, start=None, stop=None) -> CheckResult:
    """Within ``within`` [s] of the window start the signal enters the region and stays
    in it for ``hold`` [s] (``None``: to the end of the window).

    Robust semantics of the STL formula F_[0,within] G_[0,hold] (v in region):
    margin = max over candidate entry samples t* <= start + within of
    min over samples in [t*, t* + hold] of the signed distance to the region's edge.
    So a pass's margin says how deep inside the band the best interval stays, a failure's
    how far the best attempt is from the band. A candidate whose hold interval runs past
    the end of the window (``stop``) or of the data cannot be confirmed and does not count;
    one that ends before them counts whatever the sample times (its samples are all known).
    ``details`` also gives the settling time (first t* whose interval stays inside), in
    seconds.
    """
    t, y = _as_arrays(t, y)
    if within < 0 or (hold is not None and hold < 0):
        raise ValueError("within and hold must be non-negative")
    mask = _window_mask(t, start, stop)
    if not mask.any():
        return _empty("settles", start, stop)
    tw = t[mask]
    rho, v, lower, upper = bound_robustness(y[mask], below=below, above=above, target=target,
                                            band=band, absolute=absolute)
    t0 = tw[0] if start is None else start
    cand = np.nonzero(tw <= t0 + within + _EDGE)[0]
    n = len(tw)
    if hold is None:
        # min over [t*, end]: suffix minimum
        suffix = np.minimum.accumulate(rho[::-1])[::-1]
        h = suffix[cand]
        ends = np.full(len(cand), n)
        ok = np.ones(len(cand), dtype=bool)
    else:
        ends = np.searchsorted(tw, tw[cand] + hold + _EDGE, side="right")
        # the hold must fit before the end of what is known: the window's end, or the
        # data's end if they stop earlier (not the last sample inside the window)
        known = t[-1] if stop is None else min(stop, t[-1])
        ok = tw[cand] + hold <= known + _EDGE
        h, _ = range_extrema(rho, cand, ends, maximum=False)
        h = np.where(ok, h, -np.inf)
    if len(cand) == 0 or not np.any(ok):
        return CheckResult(False, None, None,
                           "settles: the data end before a full hold interval fits")
    best = int(np.argmax(h))
    margin = float(h[best])
    k0, k1 = int(cand[best]), int(ends[best])
    worst_index = k0 + int(np.argmin(rho[k0:k1]))
    inside = np.nonzero(h >= 0)[0]
    settling = float(tw[cand[inside[0]]] - t0) if len(inside) else None
    passed = bool(margin >= 0)
    if passed:
        msg = (f"inside the band from t = {tw[cand[inside[0]]]:.4f} s; closest approach to "
               f"its edge at t = {tw[worst_index]:.4f} s")
    else:
        msg = (f"does not settle within {within:g} s; best attempt from t = {tw[k0]:.4f} s "
               f"leaves the band by {-margin:.6g} at t = {tw[worst_index]:.4f} s")
    plot = {"t": tw, "y": v, "lower": np.full(tw.shape, lower, dtype=float),
            "upper": np.full(tw.shape, upper, dtype=float), "abs": bool(absolute),
            "deadline": float(t0 + within)}
    return CheckResult(passed, margin, float(tw[worst_index]), msg, plot,
                       {"settling_time": settling, "entry_time": float(tw[k0])})


def eventually(t, y, *, within: float, hold: float = 0.0, **bound) -> CheckResult:
    """Within ``within`` [s] the signal enters the region (and stays ``hold`` [s], default 0).

    Margin = max over t <= start + within of the signed distance to the region's edge
    (with hold = 0): robust semantics of F_[0,within] (v in region).
    """
    return settles(t, y, within=within, hold=hold, **bound)


# --------------------------------------------------------------------------------------
# events


def no_event(t, flag, *, events=(), name: str = "fallen", start=None, stop=None) -> CheckResult:
    """A Boolean signal is never true in the window and no event called ``name`` was
    recorded. No margin (a Boolean has none); the worst time is the first occurrence."""
    t = np.asarray(t, dtype=float)
    flag = np.asarray(flag)
    mask = _window_mask(t, start, stop)
    if not mask.any():
        return _empty("no_event", start, stop)
    tw, fw = t[mask], flag[mask].astype(float) != 0
    times = []
    for e in events:  # dicts {"name"|"kind", "time"|"t"} or verifier.log Event objects
        kind = e.get("name", e.get("kind")) if isinstance(e, dict) else getattr(e, "kind", None)
        te = (e.get("time", e.get("t")) if isinstance(e, dict) else getattr(e, "time", None))
        if kind == name and te is not None and (start is None or te >= start - _EDGE) \
                and (stop is None or te <= stop + _EDGE):
            times.append(float(te))
    if fw.any():
        times.append(float(tw[np.argmax(fw)]))
    plot = {"t": tw, "y": fw.astype(float), "lower": np.zeros(tw.shape),
            "upper": np.zeros(tw.shape)}
    if times:
        first = min(times)
        return CheckResult(False, None, first, f"'{name}' at t = {first:.4f} s", plot)
    return CheckResult(True, None, None, f"no '{name}' in the window", plot)


OPERATORS = {"tracks": tracks, "always": always, "never": never, "settles": settles,
             "eventually": eventually, "no_event": no_event}
