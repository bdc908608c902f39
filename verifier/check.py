"""The check operators for Python users, with units.

Each operator takes a :class:`verifier.log.Signal` (``run["plant.gearbox_speed_rpm"]`` of a
simulation, ``read_log(path)["plant.theta"]`` of a log) and bounds written as quantities::

    from verifier import check
    check.always(run["plant.gearbox_speed_rpm"], below="110 rpm", absolute=True)

(``help(check.<operator>)`` gives each operator's definition and arguments; the README lists
them.)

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
The operators are those of the registry (:mod:`verifier.requirements.operators`, one module
each); on SI arrays they are in :mod:`verifier.requirements.checks`.
"""

from __future__ import annotations

from .requirements.operators import OPERATORS
from .requirements.operators.base import Result


def _named(name: str, fn):
    fn.__name__ = fn.__qualname__ = name
    fn.__module__ = __name__
    return fn


for _op in OPERATORS.values():
    globals().update({n: _named(n, f) for n, f in _op.unit_api().items()})

__all__ = [*[n for op in OPERATORS.values() for n in op.unit_api()], "Result"]
