"""``settles``: within a time the signal enters a region and stays in it for a hold time
(or to the end of the window).

Robust semantics of the STL formula F_[0,within] G_[0,hold] (v in region). ``eventually``
is the same operator with a hold of 0 s by default.

Early stop (:meth:`Settles.decide`, ``eventually`` inherits it). With a hold to the end of
the window, a sample outside the region after the last entry candidate (``start + within``)
decides the failure: every candidate's interval holds it, and each candidate's minimum can
only decrease (UPPER). With a finite hold, every candidate's interval is known once the
data pass ``start + within + hold`` (FINAL); before that, a candidate whose whole interval
is known and inside decides the pass, whose margin (a maximum over candidates) can only
increase (LOWER). The end of the window decides everything.
"""

from __future__ import annotations

import numpy as np

from .always import BoundOperator
from .base import (BOUND_ANY_OF, EDGE, FINAL, LOWER, QUANTITY, UPPER, CheckResult, as_arrays,
                   bound_of, bound_properties, bound_robustness, bound_text, bounds_in_unit,
                   constant, empty, seconds, signal_arrays, signal_text, unit_result,
                   window_closed, window_slice)
from .extrema import CHUNK, BlockTable


def _best_hold(tw, rho, c, hold, known):
    """Over the first ``c`` samples as entry candidates t*: (best candidate, its hold's end
    index, its margin, first candidate whose hold stays inside or None, any candidate fits).

    The margin of a candidate is the minimum of ``rho`` over [t*, t* + hold] (to the end
    with ``hold`` None); CHUNK candidates at a time, so that memory stays linear."""
    n = len(tw)
    if hold is None:
        h = np.minimum.accumulate(rho[::-1])[::-1][:c]   # min over [t*, end]
        best = int(np.argmax(h)) if c else 0
        inside = np.nonzero(h >= 0)[0]
        return best, n, (float(h[best]) if c else None), \
            (int(inside[0]) if len(inside) else None), c > 0
    table = BlockTable(rho, np.minimum)
    best, best_end, best_h, first_inside, fits = 0, n, None, None, False
    for s in range(0, c, CHUNK):
        tc = tw[s:min(c, s + CHUNK)]
        ends = np.searchsorted(tw, tc + hold + EDGE, side="right")
        # the hold must fit before the end of what is known: the window's end, or the
        # data's end if they stop earlier (not the last sample inside the window)
        ok = tc + hold <= known + EDGE
        fits = fits or bool(ok.any())
        h = table.query(np.arange(s, s + len(tc)), ends)
        h = np.where(ok, h, -np.inf)
        k = int(np.argmax(h))
        if best_h is None or h[k] > best_h:
            best, best_end, best_h = s + k, int(ends[k]), float(h[k])
        if first_inside is None:
            inside = np.nonzero(h >= 0)[0]
            if len(inside):
                first_inside = s + int(inside[0])
    return best, best_end, best_h, first_inside, fits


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
    t, y = as_arrays(t, y)
    if within < 0 or (hold is not None and hold < 0):
        raise ValueError("within and hold must be non-negative")
    w = window_slice(t, start, stop)
    tw = t[w]
    if not len(tw):
        return empty("settles", start, stop)
    rho, v, lower, upper = bound_robustness(y[w], below=below, above=above, target=target,
                                            band=band, absolute=absolute)
    t0 = tw[0] if start is None else start
    # the candidates t* <= t0 + within are the first c samples (the times increase)
    c = int(np.searchsorted(tw, t0 + within + EDGE, side="right"))
    known = t[-1] if stop is None else min(stop, t[-1])
    best, k1, margin, first_inside, fits = _best_hold(tw, rho, c, hold, known)
    if c == 0 or not fits:
        return CheckResult(False, None, None,
                           "settles: the data end before a full hold interval fits")
    k0 = best
    worst_index = k0 + int(np.argmin(rho[k0:k1]))
    settling = float(tw[first_inside] - t0) if first_inside is not None else None
    passed = bool(margin >= 0)
    if passed:
        msg = (f"inside the band from t = {tw[first_inside]:.4f} s; closest approach to "
               f"its edge at t = {tw[worst_index]:.4f} s")
    else:
        msg = (f"does not settle within {within:g} s; best attempt from t = {tw[k0]:.4f} s "
               f"leaves the band by {-margin:.6g} at t = {tw[worst_index]:.4f} s")
    plot = {"t": tw, "y": v, "lower": constant(lower, len(tw)),
            "upper": constant(upper, len(tw)), "abs": bool(absolute),
            "deadline": float(t0 + within)}
    return CheckResult(passed, margin, float(tw[worst_index]), msg, plot,
                       {"settling_time": settling, "entry_time": float(tw[k0])})


def settles_with_units(*signal, within, hold=None, below=None, above=None, target=None,
                       band=None, absolute=False, start=None, stop=None, unit=None):
    """Within ``within`` of the window start the signal enters the region and stays there
    for ``hold`` (None: to the end). Margin in the signal's unit."""
    t, y, unit = signal_arrays(signal, unit, "settles")
    return unit_result(settles(t, y, within=seconds(within, "within"),
                               hold=seconds(hold, "hold"),
                               **bounds_in_unit(unit, below, above, target, band),
                               absolute=absolute, start=seconds(start, "start"),
                               stop=seconds(stop, "stop")), unit)


#: the schema of a settling body (shared with eventually)
SETTLE_DESCRIPTION = ("Within 'within' of the window start the signal enters the region and "
                      "stays in it for 'hold' (settles: default to the end; eventually: "
                      "default 0 s).")


def settle_defs() -> dict:
    """The ``$defs`` entry ``settle`` (the body of settles and eventually)."""
    return {"settle": {"description": SETTLE_DESCRIPTION, "type": "object",
                       "additionalProperties": False, "required": ["signal", "within"],
                       "anyOf": BOUND_ANY_OF,
                       "properties": bound_properties({"within": QUANTITY,
                                                       "hold": QUANTITY})}}


class Settles(BoundOperator):
    name = "settles"
    description = ("Within 'within' of the window start the signal enters the region and "
                   "stays in it for 'hold' (default: to the end of the window).")
    time_keys = ("within", "hold")
    display_keys = ("band", "below", "above")
    #: the hold when the body has none (None: to the end of the window)
    default_hold = None
    check = staticmethod(settles)

    def schema(self) -> dict:
        return {"$ref": "#/$defs/settle"}

    def defs(self) -> dict:
        return settle_defs()

    def validate(self, node, cpath, body, params, start, stop):
        if "hold" in params and params.get("within", 0) + params["hold"] > stop - start + 1e-9:
            raise node.error(f"{cpath}.hold", f"within + hold ({params['within'] + params['hold']:g}"
                             f" s) is longer than the window ({stop - start:g} s)")

    def evaluate(self, req, t, y, signal, signals, events, window) -> CheckResult:
        p = req.params
        bound = {k: p[k] for k in ("below", "above", "target", "band") if k in p}
        return self.check(t, y, within=p["within"], hold=p.get("hold", self.default_hold),
                          absolute=p["abs"], **bound, **window)

    def decide(self, req, t, y, signals, events, window, new):
        """FINAL, UPPER or LOWER as the module docstring says; else pending."""
        if window_closed(t, window):
            return FINAL
        p = req.params
        hold = p.get("hold", self.default_hold)
        w = window_slice(t, window["start"], window["stop"])
        tw = t[w]
        deadline = window["start"] + p["within"]
        c = int(np.searchsorted(tw, deadline + EDGE, side="right"))
        if hold is None:
            if c == 0 or c >= len(tw):   # a later sample may still be an entry candidate
                return None
            # from the last candidate on; the samples after it seen by an earlier call were
            # checked then (had one been outside, the failure would be decided already)
            first = c - 1 if c - 1 >= new - w.start - 1 else new - w.start
            rho = bound_robustness(y[w][first:], absolute=p["abs"], **bound_of(p))[0]
            return UPPER if len(rho) and rho.min() < 0 else None
        if len(tw) and tw[-1] > deadline + hold + EDGE:
            return FINAL
        res = self.check(t, y, within=p["within"], hold=hold, absolute=p["abs"],
                         **bound_of(p), **window)
        return LOWER if res.passed else None

    def message(self, req, res) -> str:
        at = "" if res.worst_time is None else f" at t = {res.worst_time:.3f} s"
        d, u, what, bound = res.details, req.unit, signal_text(req), bound_text(req)
        m = req.margin_in_unit(res.margin)
        st = d.get("settling_time")
        if res.passed:
            return (f"{what} inside ({bound}) from t = {d['entry_time']:.3f} s "
                    f"(settling time {st:.3f} s, allowed {req.raw['within']}); closest to "
                    f"the edge{at}")
        return (f"{what} does not settle ({bound}) within {req.raw['within']}: best attempt "
                f"from t = {d['entry_time']:.3f} s leaves the band by {-m:.4g} {u}{at}")

    def plot(self, ax, data, result) -> None:
        super().plot(ax, data, result)
        if "deadline" in data:
            ax.axvline(data["deadline"], color="0.4", ls=":", lw=1, label="deadline")

    def array_api(self):
        return {"settles": settles}

    def unit_api(self):
        return {"settles": settles_with_units}


OPERATOR = Settles()
