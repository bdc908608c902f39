"""Robustness: a requirement's margin normalised by its tolerance, so margins compare.

A margin is in the requirement's own unit (cm, rpm, deg); a search over several
requirements needs one number, and 1.2 cm of tracking margin against 54 rpm of speed margin
says nothing until each is divided by what the requirement allows:

==========================  ===========================================================
check                       scale of the margin (the operator's ``scale_keys``)
==========================  ===========================================================
a tracking requirement      its ``tolerance``
target band                 ``band``
``below`` / ``above``       ``|bound|`` (110 rpm for ``|speed| below 110 rpm``);
                            half the width when both are given
a Boolean requirement       none: +1 when it holds, -1 when it fails
==========================  ===========================================================

A normalised margin of 0.1 means the signal came within 10 % of the tolerance of the
violation; negative means violated. A bound of zero has no scale: the margin is then taken
in the requirement's unit as is. A failure without a margin (the run stopped before the end
of the window, a non-finite value) counts as -1, a passing Boolean one as +1 (it never limits
the minimum of requirements that have margins, which are at most 1).

A capability search (``search:``) is normalised by its required minimum:
(found - minimum) / |minimum|, -1 when even its lower end fails.
"""

from __future__ import annotations

from typing import Iterable

from ..units import parse_quantity

#: normalised margin of a requirement that fails without a measured margin
FAILED = -1.0
#: normalised margin of a Boolean requirement that holds
HOLDS = 1.0


def requirement_scale(req) -> float | None:
    """Tolerance of ``req`` (a bound :class:`~verifier.requirements.loader.Requirement`) in
    its display unit, or None when it has none (a Boolean requirement, a zero bound)."""
    from ..requirements.operators import operator
    raw = req.raw
    op = operator(req.check)
    keys = op.scale_keys(raw)
    if keys is None:
        return None
    try:
        values = [parse_quantity(raw[k], req.unit) for k in keys] \
            if req.unit not in ("", "1") else [_plain(raw[k]) for k in keys]
    except Exception:   # a unit pint cannot convert back (none of the shipped files)
        return None
    if len(values) == 2 and op.two_sided:
        scale = abs(values[0] - values[1]) / 2.0
    else:
        scale = abs(values[0])
    return scale if scale > 0 else None


def _plain(text) -> float:
    from ..units import ureg
    return float(ureg.Quantity(str(text)).to_base_units().magnitude)


def normalised(req, result) -> float:
    """Normalised margin of one :class:`RequirementResult` of ``req``."""
    if result.margin is None:
        return FAILED if not result.passed else HOLDS
    scale = requirement_scale(req)
    value = float(result.margin) / scale if scale else float(result.margin)
    if not result.passed and value > 0:   # a failure is never reported as robust
        value = FAILED
    return value


def run_margins(rf, results: Iterable) -> dict[str, float]:
    """``{requirement id: normalised margin}`` of one run's results."""
    reqs = {r.id: r for r in rf.requirements}
    return {res.id: normalised(reqs[res.id], res) for res in results}


def search_margin(search) -> float:
    """Normalised margin of a :class:`~verifier.requirements.runs.SearchOutcome`."""
    if search.found is None:
        return FAILED
    scale = abs(search.minimum) or 1.0
    return (search.found - search.minimum) / scale


def robustness(margins: dict[str, float]) -> float:
    """The smallest normalised margin: negative if and only if something is violated."""
    return min(margins.values()) if margins else HOLDS
