"""The check operators for Python users, with units.

Each operator takes a :class:`verifier.log.Signal` (``run["plant.gearbox_speed_rpm"]`` of a
simulation, ``read_log(path)["plant.theta"]`` of a log) and bounds written as quantities::

    from verifier import check
    check.always(run["plant.gearbox_speed_rpm"], below="110 rpm", absolute=True)
    check.settles(run["plant.theta"], target="0 deg", band="2 deg", within="3 s")
    check.tracks(run["plant.x_t"], run["scenario.x_ref"], tolerance="10 cm", lag="1 s")

Units:

- a **bound** (``below``, ``above``, ``target``, ``band``, ``tolerance``) may be a string
  (``"110 rpm"``) or a pint quantity (of any registry), converted to the unit the signal's
  values are in (its ``unit``: the FMU's declared unit, e.g. ``rpm`` for
  ``plant.gearbox_speed_rpm``, ``rad`` for ``plant.theta``); a **bare number is in the
  signal's unit** (``below=110`` on ``plant.gearbox_speed_rpm`` means 110 rpm);
- a **time** (``lag``, ``within``, ``hold``, ``start``, ``stop``) may be a quantity; a bare
  number is in seconds;
- the result's ``margin`` is in the signal's unit, named by ``result.unit``
  (``result.margin_quantity`` gives it as a quantity of :data:`verifier.units.ureg`).

Arrays work too: ``check.always(t, values, unit="rpm", below="110 rpm")`` (``unit`` is what
``values`` are in; without it only bare numbers are accepted, in the unit of ``values``).
The operators themselves, on SI arrays, are in :mod:`verifier.requirements.checks`.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from .requirements import checks as _ops
from .requirements.checks import CheckResult
from .units import fmi_unit_to_pint
from .units import ureg

__all__ = ["tracks", "always", "never", "settles", "eventually", "no_event", "Result"]


@dataclass
class Result(CheckResult):
    """A :class:`~verifier.requirements.checks.CheckResult` whose ``margin`` (and plot
    arrays) are in ``unit``, the unit of the signal's values."""

    unit: str = ""

    @property
    def margin_quantity(self):
        """The margin as a pint quantity (None when there is none)."""
        if self.margin is None:
            return None
        return ureg.Quantity(self.margin, fmi_unit_to_pint(self.unit) or "dimensionless")


def _quantity(value):
    """``value`` as a quantity of our registry, or None for a bare number."""
    if isinstance(value, bool):
        raise TypeError(f"expected a number or a quantity, got {value!r}")
    if isinstance(value, (int, float, np.integer, np.floating)):
        return None
    if isinstance(value, str):
        try:
            q = ureg.Quantity(value.strip())
        except Exception:
            raise ValueError(f"not a quantity: {value!r} (write e.g. '110 rpm')") from None
        return q if hasattr(q, "units") else ureg.Quantity(q)
    if hasattr(value, "magnitude") and hasattr(value, "units"):   # pint, any registry
        return ureg.Quantity(value.magnitude, str(value.units))
    raise TypeError(f"expected a number or a quantity, got {value!r}")


def _in_unit(value, unit: str | None, what: str):
    """``value`` in ``unit`` (pint text; None: the values' unit is unknown)."""
    if value is None:
        return None
    q = _quantity(value)
    if q is None:
        return float(value)
    if unit is None:
        raise ValueError(f"{what}={value!r} has a unit but the signal's unit is not known: "
                         "pass the Signal, or unit= with arrays")
    target = fmi_unit_to_pint(unit) or "dimensionless"
    try:
        return float(q.to(target).magnitude)
    except Exception:
        raise ValueError(f"{what}={value!r} cannot be expressed in {unit or '1'}, the unit of "
                         "the signal") from None


def _seconds(value, what: str):
    return _in_unit(value, "s", what)


def _signal(args, unit, name: str):
    """(t, values, unit) from (Signal,) or (t, values)."""
    if len(args) == 1:
        sig = args[0]
        if not hasattr(sig, "t") or not hasattr(sig, "values"):
            raise TypeError(f"{name}() takes a Signal, or t and values")
        return np.asarray(sig.t, float), np.asarray(sig.values), \
            unit if unit is not None else getattr(sig, "unit", "")
    if len(args) == 2:
        return np.asarray(args[0], float), np.asarray(args[1]), unit
    raise TypeError(f"{name}() takes a Signal, or t and values")


def _result(res: CheckResult, unit: str | None) -> Result:
    return Result(**{f.name: getattr(res, f.name) for f in fields(CheckResult)},
                  unit=unit or "")


def _bounds(unit, below, above, target, band):
    return {k: _in_unit(v, unit, k) for k, v in
            (("below", below), ("above", above), ("target", target), ("band", band))
            if v is not None}


def always(*signal, below=None, above=None, target=None, band=None, absolute=False,
           start=None, stop=None, unit=None) -> Result:
    """Every sample in [start, stop] is inside the bound (``|values|`` with ``absolute``):
    ``above <= v <= below``, or ``|v - target| <= band``. Margin = smallest distance to the
    edge, in the signal's unit. Bounds and times as in the module docstring."""
    t, y, unit = _signal(signal, unit, "always")
    return _result(_ops.always(t, y, **_bounds(unit, below, above, target, band),
                               absolute=absolute, start=_seconds(start, "start"),
                               stop=_seconds(stop, "stop")), unit)


def never(*signal, above=None, below=None, absolute=False, start=None, stop=None,
          unit=None) -> Result:
    """No sample in [start, stop] goes above ``above`` (or below ``below``)."""
    t, y, unit = _signal(signal, unit, "never")
    return _result(_ops.never(t, y, **_bounds(unit, below, above, None, None),
                              absolute=absolute, start=_seconds(start, "start"),
                              stop=_seconds(stop, "stop")), unit)


def settles(*signal, within, hold=None, below=None, above=None, target=None, band=None,
            absolute=False, start=None, stop=None, unit=None) -> Result:
    """Within ``within`` of the window start the signal enters the region and stays there
    for ``hold`` (None: to the end). Margin in the signal's unit."""
    t, y, unit = _signal(signal, unit, "settles")
    return _result(_ops.settles(t, y, within=_seconds(within, "within"),
                                hold=_seconds(hold, "hold"),
                                **_bounds(unit, below, above, target, band), absolute=absolute,
                                start=_seconds(start, "start"), stop=_seconds(stop, "stop")),
                   unit)


def eventually(*signal, within, hold=0.0, below=None, above=None, target=None, band=None,
               absolute=False, start=None, stop=None, unit=None) -> Result:
    """Within ``within`` the signal enters the region (and stays ``hold``, default 0 s)."""
    t, y, unit = _signal(signal, unit, "eventually")
    return _result(_ops.eventually(t, y, within=_seconds(within, "within"),
                                   hold=_seconds(hold, "hold"),
                                   **_bounds(unit, below, above, target, band),
                                   absolute=absolute, start=_seconds(start, "start"),
                                   stop=_seconds(stop, "stop")), unit)


def tracks(*signals, tolerance, lag, start=None, stop=None, unit=None) -> Result:
    """For every t in the window there is tau in [0, lag] with |y(t) - r(t - tau)| <=
    tolerance. ``tracks(signal, reference, ...)`` with two Signals (the reference is
    converted to the signal's unit), or ``tracks(t, y, t_ref, r, unit=..., ...)`` with
    arrays in one unit. Margin = tolerance - the largest such distance, in the signal's
    unit; a bare ``tolerance`` is in that unit, a bare ``lag`` in seconds."""
    if len(signals) == 2:
        signal, reference = signals
        unit = getattr(signal, "unit", "") if unit is None else unit
        r_unit = fmi_unit_to_pint(getattr(reference, "unit", "")) or "dimensionless"
        scale = float(ureg.Quantity(1.0, r_unit).to(fmi_unit_to_pint(unit) or "dimensionless")
                      .magnitude)
        t, y = np.asarray(signal.t, float), np.asarray(signal.values, float)
        t_ref, r = np.asarray(reference.t, float), np.asarray(reference.values, float) * scale
    elif len(signals) == 4:
        t, y, t_ref, r = (np.asarray(a, float) for a in signals)
    else:
        raise TypeError("tracks() takes a signal and a reference Signal, or t, y, t_ref, r")
    return _result(_ops.tracks(t, y, t_ref, r, tolerance=_in_unit(tolerance, unit, "tolerance"),
                               lag=_seconds(lag, "lag"), start=_seconds(start, "start"),
                               stop=_seconds(stop, "stop")), unit)


def no_event(*signal, events=(), name: str | None = None, start=None, stop=None) -> Result:
    """A Boolean signal (``plant.fallen``) is never true in the window, and no event called
    ``name`` (default ``fallen``) is in ``events`` (``run.events``). ``no_event(signal)``
    or ``no_event(t, flag)``. No margin: a Boolean has none."""
    t, flag, _ = _signal(signal, "", "no_event")
    return _result(_ops.no_event(t, flag, events=events, name=name or "fallen",
                                 start=_seconds(start, "start"), stop=_seconds(stop, "stop")),
                   "")
