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


class RangeExtrema:
    """Minimum and maximum of ``v[lo:hi]`` for many half-open index ranges at once.

    A sparse table: level k holds the extrema of every run of 2**k samples, so any range
    is the union of two overlapping runs. Building costs O(n log n); each query O(1),
    vectorised over arrays of ranges. Empty ranges give (+inf, -inf).
    """

    def __init__(self, values: np.ndarray):
        v = np.asarray(values, dtype=float)
        n = len(v)
        self.n = n
        levels = max(1, int(np.floor(np.log2(n))) + 1) if n else 1
        self._min = np.full((levels, max(n, 1)), np.inf)
        self._max = np.full((levels, max(n, 1)), -np.inf)
        if n:
            self._min[0, :n] = v
            self._max[0, :n] = v
        span = 1
        for k in range(1, levels):
            m = n - 2 * span + 1  # number of runs of length 2*span
            self._min[k, :m] = np.minimum(self._min[k - 1, :m], self._min[k - 1, span:span + m])
            self._max[k, :m] = np.maximum(self._max[k - 1, :m], self._max[k - 1, span:span + m])
            span *= 2

    def query(self, lo, hi):
        lo = np.asarray(lo, dtype=np.int64)
        hi = np.asarray(hi, dtype=np.int64)
        length = hi - lo
        empty = length <= 0
        safe = np.where(empty, 1, length)
        k = np.floor(np.log2(safe)).astype(np.int64)
        lo_s = np.where(empty, 0, lo)
        hi_s = np.where(empty, 1, hi) - (np.int64(1) << k)
        vmin = np.minimum(self._min[k, lo_s], self._min[k, hi_s])
        vmax = np.maximum(self._max[k, lo_s], self._max[k, hi_s])
        return np.where(empty, np.inf, vmin), np.where(empty, -np.inf, vmax)


# --------------------------------------------------------------------------------------
# helpers


def _window_mask(t: np.ndarray, start: float | None, stop: float | None) -> np.ndarray:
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
    inner_min, inner_max = RangeExtrema(r).query(lo, hi)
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
    return CheckResult(bool(margin >= 0), margin, float(tw[i]), msg, plot,
                       {"worst_value": float(v[i])})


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
    the end of the data cannot be confirmed and does not count. ``details`` also gives the
    settling time (first t* whose interval stays inside), in seconds.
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
        ok = tw[cand] + hold <= tw[-1] + _EDGE
        h, _ = RangeExtrema(rho).query(cand, ends)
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
