"""``always``: a bound predicate holds at every sample of the window.

The region is ``above <= v <= below`` (v = |y| with ``abs: true``) or ``|y - target| <=
band``. Margin = the smallest signed distance of a sample to the region's edge, in the
unit of y (``below: 110 rpm`` with a peak of 100 rpm: 10 rpm).

Early stop (:meth:`BoundOperator.decide`): a sample outside the region decides the failure,
whose margin, a minimum over time, can only decrease as the run goes on (UPPER); it is final
once a non-finite sample made it -inf, or once the window has ended.
"""

from __future__ import annotations

import numpy as np

from .base import (BOUND_ANY_OF, FINAL, UPPER, CheckOperator, CheckResult, as_arrays,
                   bound_of, bound_properties, bound_robustness, bound_text, bounds_in_unit,
                   constant, empty, new_in_window, on_partial_data, seconds, signal_arrays,
                   signal_text, uncovered, unit_result, window_closed, window_slice)


def always(t, y, *, below=None, above=None, target=None, band=None, absolute=False,
           start=None, stop=None) -> CheckResult:
    """The bound holds at every sample in [start, stop].

    Margin = min over the window of the signed distance to the region's edge (in the unit
    of y): e.g. ``below: 110 rpm`` with a peak of 100 rpm gives a margin of 10 rpm.
    """
    t, y = as_arrays(t, y)
    w = window_slice(t, start, stop)
    tw = t[w]
    if not len(tw):
        return empty("always", start, stop)
    rho, v, lower, upper = bound_robustness(y[w], below=below, above=above, target=target,
                                            band=band, absolute=absolute)
    i = int(np.argmin(rho))
    margin = float(rho[i])
    what = "|signal|" if absolute else "signal"
    msg = f"worst {what} {v[i]:.6g} at t = {tw[i]:.4f} s"
    plot = {"t": tw, "y": v, "lower": constant(lower, len(tw)),
            "upper": constant(upper, len(tw)), "abs": bool(absolute)}
    res = CheckResult(bool(margin >= 0), margin, float(tw[i]), msg, plot,
                      {"worst_value": float(v[i])})
    return on_partial_data(res, uncovered(t, start, stop))


def always_with_units(*signal, below=None, above=None, target=None, band=None,
                      absolute=False, start=None, stop=None, unit=None):
    """Every sample in [start, stop] is inside the bound (``|values|`` with ``absolute``):
    ``above <= v <= below``, or ``|v - target| <= band``. Margin = smallest distance to the
    edge, in the signal's unit. Bounds and times as in the module docstring."""
    t, y, unit = signal_arrays(signal, unit, "always")
    return unit_result(always(t, y, **bounds_in_unit(unit, below, above, target, band),
                              absolute=absolute, start=seconds(start, "start"),
                              stop=seconds(stop, "stop")), unit)


class BoundOperator(CheckOperator):
    """A bound on a Real signal whose finding is its worst value."""

    value_keys = ("below", "above", "target", "band")

    def evaluate(self, req, t, y, signal, signals, events, window) -> CheckResult:
        return self.check(t, y, absolute=req.params["abs"], **bound_of(req.params), **window)

    def region(self, params: dict) -> dict:
        """The allowed region as :func:`always`'s bound keys (below, above, target, band)."""
        return bound_of(params)

    def decide(self, req, t, y, signals, events, window, new):
        """FINAL once the window has ended or a non-finite sample is in it (margin -inf,
        reported as none; worst time its first such sample); UPPER once a sample of it is
        outside the region; else pending."""
        if window_closed(t, window):
            return FINAL
        w = new_in_window(t, window, new)
        if w.stop <= w.start:
            return None
        rho = bound_robustness(y[w], absolute=req.params["abs"], **self.region(req.params))[0]
        worst = float(rho.min())
        if worst == -np.inf:
            return FINAL
        return UPPER if worst < 0 else None

    def message(self, req, res) -> str:
        at = "" if res.worst_time is None else f" at t = {res.worst_time:.3f} s"
        worst = req.margin_in_unit(res.details["worst_value"])
        return (f"worst {signal_text(req)} = {worst:.4g} {req.unit}{at} "
                f"({req.check} {bound_text(req)})")


class Always(BoundOperator):
    name = "always"
    description = ("At every sample of the window: above <= signal <= below (|signal| with "
                   "abs: true), or |signal - target| <= band.")
    display_keys = ("below", "above", "band")
    check = staticmethod(always)

    def schema(self) -> dict:
        return {"$ref": "#/$defs/bound"}

    def defs(self) -> dict:
        return {"bound": {"description": self.description, "type": "object",
                          "additionalProperties": False, "required": ["signal"],
                          "anyOf": BOUND_ANY_OF, "properties": bound_properties()}}

    def array_api(self):
        return {"always": always}

    def unit_api(self):
        return {"always": always_with_units}


OPERATOR = Always()
