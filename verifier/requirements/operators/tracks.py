"""``tracks``: the signal follows a reference within a tolerance, allowing a delay.

The paper's section II requirement "follow the setpoint within +/-10 cm with a time
tolerance of 1 s": for every t in the window there is a tau in [0, lag] with
|y(t) - r(t - tau)| <= tol. Margin = tol - max_t min_tau |y(t) - r(t - tau)|. The reference
``r`` is the linear interpolation of its samples (what a sampled log holds).

Early stop: a sample farther than the tolerance from the lagged reference decides the
failure, whose margin (tolerance - a maximum over time) can only decrease (UPPER); the end of
the window decides everything. The distance at t needs the reference on [t - lag, t] only,
so the data so far give it exactly.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from ...units import convert
from .base import (EDGE, FINAL, QUANTITY, SIGNAL, UPPER, VALUE, WINDOW, CheckOperator,
                   CheckResult, Unavailable, as_arrays, empty, in_unit, new_in_window, seconds,
                   unit_result, window_closed, window_slice)
from .extrema import CHUNK, BlockTable


def _distance_chunks(t, y, t_ref, r, lag: float):
    """``(start, stop, d, gmin, gmax)`` of :func:`tracking_distance`, CHUNK samples at a
    time (the whole-signal intermediates would cost a dozen copies of the signal)."""
    tables = (BlockTable(r, np.minimum), BlockTable(r, np.maximum)) if len(r) else None
    for s in range(0, len(t), CHUNK):
        tc, yc = t[s:s + CHUNK], y[s:s + CHUNK]
        a = np.maximum(tc - lag, t_ref[0])
        b = np.minimum(tc, t_ref[-1])
        valid = b >= a - EDGE
        b = np.maximum(a, b)
        ra = np.interp(a, t_ref, r)
        rb = np.interp(b, t_ref, r)
        lo = np.searchsorted(t_ref, a, side="right")
        hi = np.searchsorted(t_ref, b, side="left")
        inner_min, inner_max = (tab.query(lo, hi) for tab in tables)
        gmin = np.minimum(np.minimum(ra, rb), inner_min)
        gmax = np.maximum(np.maximum(ra, rb), inner_max)
        d = np.maximum(0.0, np.maximum(gmin - yc, yc - gmax))
        d = np.where(np.isfinite(yc), d, np.inf)
        d = np.where(valid, d, np.inf)
        yield s, s + len(tc), d, gmin, gmax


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
    d, gmin, gmax = (np.empty(len(t)) for _ in range(3))
    for s, e, dc, lo, hi in _distance_chunks(t, y, t_ref, r, lag):
        d[s:e], gmin[s:e], gmax[s:e] = dc, lo, hi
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
    t, y = as_arrays(t, y)
    t_ref, r = as_arrays(t_ref, r)
    if tolerance < 0 or lag < 0:
        raise ValueError("tolerance and lag must be non-negative")
    w = window_slice(t, start, stop)
    tw, yw = t[w], y[w]
    if not len(tw):
        return empty("tracks", start, stop)
    lower, upper = np.empty(len(tw)), np.empty(len(tw))
    i, worst = 0, None
    for s, e, d, gmin, gmax in _distance_chunks(tw, yw, t_ref, r, lag):
        np.subtract(gmin, tolerance, out=lower[s:e])
        np.add(gmax, tolerance, out=upper[s:e])
        k = int(np.argmax(d))
        # the first largest distance of the whole window (a NaN counts as the largest,
        # as np.argmax takes it)
        if worst is None or (np.isnan(d[k]) and not np.isnan(worst)) or d[k] > worst:
            i, worst = s + k, d[k]
    worst = float(worst)
    margin = tolerance - worst
    passed = bool(margin >= 0)
    msg = (f"largest distance to the lagged reference {worst:.6g} at t = {tw[i]:.4f} s "
           f"(tolerance {tolerance:.6g})")
    plot = {"t": tw, "y": yw, "reference": np.interp(tw, t_ref, r),
            "lower": lower, "upper": upper}
    return CheckResult(passed, margin, float(tw[i]), msg, plot,
                       {"max_distance": worst, "distance_at_worst": worst})


def tracks_with_units(*signals, tolerance, lag, start=None, stop=None, unit=None):
    """For every t in the window there is tau in [0, lag] with |y(t) - r(t - tau)| <=
    tolerance. ``tracks(signal, reference, ...)`` with two Signals (the reference is
    converted to the signal's unit), or ``tracks(t, y, t_ref, r, unit=..., ...)`` with
    arrays in one unit. Margin = tolerance - the largest such distance, in the signal's
    unit; a bare ``tolerance`` is in that unit, a bare ``lag`` in seconds."""
    if len(signals) == 2:
        signal, reference = signals
        unit = getattr(signal, "unit", "") if unit is None else unit
        scale = float(convert(1.0, getattr(reference, "unit", ""), unit))
        t, y = np.asarray(signal.t, float), np.asarray(signal.values, float)
        t_ref, r = np.asarray(reference.t, float), np.asarray(reference.values, float) * scale
    elif len(signals) == 4:
        t, y, t_ref, r = (np.asarray(a, float) for a in signals)
    else:
        raise TypeError("tracks() takes a signal and a reference Signal, or t, y, t_ref, r")
    return unit_result(tracks(t, y, t_ref, r, tolerance=in_unit(tolerance, unit, "tolerance"),
                              lag=seconds(lag, "lag"), start=seconds(start, "start"),
                              stop=seconds(stop, "stop")), unit)


class Tracks(CheckOperator):
    name = "tracks"
    description = ("For every t in the window there is tau in [0, lag] with |signal(t) - "
                   "reference(t - tau)| <= tolerance.")
    time_keys = ("lag",)
    value_keys = ("tolerance",)
    display_keys = ("tolerance",)

    def schema(self) -> dict:
        return {"description": self.description, "type": "object",
                "additionalProperties": False,
                "required": ["signal", "reference", "tolerance", "lag"],
                "properties": {"signal": SIGNAL, "reference": SIGNAL, "tolerance": VALUE,
                               "lag": QUANTITY, **WINDOW}}

    def evaluate(self, req, t, y, signal, signals, events, window) -> CheckResult:
        from ..evaluate import values_in
        ref = signals.get(req.reference)
        if ref is None:
            raise Unavailable(f"signal '{req.reference}' is not in the run's data")
        r = values_in(ref, req.signal_unit)
        p = req.params
        return tracks(t, y, np.asarray(ref.t, float), r, tolerance=p["tolerance"],
                      lag=p["lag"], **window)

    def decide(self, req, t, y, signals, events, window, new):
        """FINAL once the window has ended; UPPER once a new sample of it is farther than
        the tolerance from the lagged reference (or not finite); else pending."""
        from ..evaluate import values_in
        if window_closed(t, window):
            return FINAL
        ref = signals.get(req.reference)
        w = new_in_window(t, window, new)
        if ref is None or w.stop <= w.start:
            return None
        lag, t_ref = req.params["lag"], np.asarray(ref.t, float)
        # the distances need the reference from the last sample at or before t - lag on
        j = max(int(np.searchsorted(t_ref, t[w.start] - lag, side="right")) - 1, 0)
        r = values_in(SimpleNamespace(values=np.asarray(ref.values)[j:], unit=ref.unit),
                      req.signal_unit)
        d = tracking_distance(t[w], y[w], t_ref[j:], r, lag)[0]
        return None if np.all(d <= req.params["tolerance"]) else UPPER

    def message(self, req, res) -> str:
        at = "" if res.worst_time is None else f" at t = {res.worst_time:.3f} s"
        dist = req.margin_in_unit(res.details["max_distance"])
        return (f"largest distance to the reference delayed by 0..{req.raw['lag']}: "
                f"{dist:.4g} {req.unit}{at} (tolerance {req.raw['tolerance']})")

    def scale_keys(self, raw):
        return ["tolerance"]

    def array_api(self):
        return {"tracks": tracks, "tracking_distance": tracking_distance}

    def unit_api(self):
        return {"tracks": tracks_with_units}


OPERATOR = Tracks()
