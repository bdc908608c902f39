"""``eventually``: within a time the signal enters a region (and stays a hold time, 0 s by
default): robust semantics of F_[0,within] (v in region), the settling operator with a
default hold of zero. It decides early as ``settles`` with a finite hold does
(:meth:`~.settles.Settles.decide`)."""

from __future__ import annotations

from .base import bounds_in_unit, seconds, signal_arrays, unit_result
from .settles import Settles, settles


def eventually(t, y, *, within: float, hold: float = 0.0, **bound):
    """Within ``within`` [s] the signal enters the region (and stays ``hold`` [s], default 0).

    Margin = max over t <= start + within of the signed distance to the region's edge
    (with hold = 0): robust semantics of F_[0,within] (v in region).
    """
    return settles(t, y, within=within, hold=hold, **bound)


def eventually_with_units(*signal, within, hold=0.0, below=None, above=None, target=None,
                          band=None, absolute=False, start=None, stop=None, unit=None):
    """Within ``within`` the signal enters the region (and stays ``hold``, default 0 s)."""
    t, y, unit = signal_arrays(signal, unit, "eventually")
    return unit_result(eventually(t, y, within=seconds(within, "within"),
                                  hold=seconds(hold, "hold"),
                                  **bounds_in_unit(unit, below, above, target, band),
                                  absolute=absolute, start=seconds(start, "start"),
                                  stop=seconds(stop, "stop")), unit)


class Eventually(Settles):
    name = "eventually"
    description = ("Within 'within' of the window start the signal enters the region (and "
                   "stays in it for 'hold', default 0 s).")
    default_hold = 0.0
    check = staticmethod(eventually)

    def array_api(self):
        return {"eventually": eventually}

    def unit_api(self):
        return {"eventually": eventually_with_units}


OPERATOR = Eventually()
