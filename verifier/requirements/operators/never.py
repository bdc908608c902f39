"""``never``: the signal never enters a forbidden region ``v > above`` (or ``v < below``).

The same as ``always`` with the complementary bound; a sample exactly on the threshold is
allowed. Margin = the distance of the closest sample to the region. It decides early as
``always`` does (:meth:`Never.region` is the complementary bound ``decide`` uses).
"""

from __future__ import annotations

from .always import BoundOperator, always
from .base import (SIGNAL, VALUE, WINDOW, CheckResult, bounds_in_unit, seconds,
                   signal_arrays, unit_result)


def never(t, y, *, above=None, below=None, absolute=False, start=None, stop=None) -> CheckResult:
    """The signal never enters the forbidden region ``v > above`` (or ``v < below``).

    Equivalent to ``always`` with the complementary bound; a sample exactly on the
    threshold is allowed. Margin = distance of the closest sample to the region.
    """
    if (above is None) == (below is None):
        raise ValueError("never needs exactly one of 'above' or 'below'")
    if above is not None:
        return always(t, y, below=above, absolute=absolute, start=start, stop=stop)
    return always(t, y, above=below, absolute=absolute, start=start, stop=stop)


def never_with_units(*signal, above=None, below=None, absolute=False, start=None, stop=None,
                     unit=None):
    """No sample in [start, stop] goes above ``above`` (or below ``below``)."""
    t, y, unit = signal_arrays(signal, unit, "never")
    return unit_result(never(t, y, **bounds_in_unit(unit, below, above, None, None),
                             absolute=absolute, start=seconds(start, "start"),
                             stop=seconds(stop, "stop")), unit)


class Never(BoundOperator):
    name = "never"
    description = ("The signal (or |signal| with abs: true) never goes above / below the "
                   "threshold.")
    value_keys = ("below", "above")
    display_keys = ("above", "below")
    two_sided = False
    check = staticmethod(never)

    def schema(self) -> dict:
        return {"description": self.description, "type": "object",
                "additionalProperties": False, "required": ["signal"],
                "oneOf": [{"required": ["above"]}, {"required": ["below"]}],
                "properties": {"signal": SIGNAL, "abs": {"type": "boolean"}, "above": VALUE,
                               "below": VALUE, **WINDOW}}

    def region(self, params: dict) -> dict:
        """The allowed region: ``above: x`` forbids v > x, i.e. allows v <= x (``below``)."""
        if "above" in params:
            return {"below": params["above"]}
        return {"above": params["below"]}

    def array_api(self):
        return {"never": never}

    def unit_api(self):
        return {"never": never_with_units}


OPERATOR = Never()
