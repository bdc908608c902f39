"""Parameter values the FMU can represent: checked in the master before any FMU call.

An FMI 2.0 ``fmi2Integer`` is a 32-bit int: a larger value handed to ``fmi2SetInteger``
wraps silently (seed 4294967297 would run the noise of seed 1 while the log records
4294967297), so a value outside the type, or outside the variable's declared ``min``/``max``
of the model description, is refused with the field that set it.
"""

from __future__ import annotations

from typing import Any, Callable

FMI2_INTEGER_MIN = -2**31
FMI2_INTEGER_MAX = 2**31 - 1


def _bound(text) -> int | None:
    if text in (None, ""):
        return None
    try:
        return int(text)
    except ValueError:
        try:
            return int(float(text))
        except (ValueError, OverflowError):
            return None


def check_representable(name: str, variable, value: Any,
                        error: Callable[[str], Exception]) -> Any:
    """``value`` if variable ``name`` (a :class:`~verifier.system.variables.VariableRecord`)
    can hold it, else ``error``."""
    if variable.type != "Integer" or isinstance(value, bool):
        return value
    if not FMI2_INTEGER_MIN <= value <= FMI2_INTEGER_MAX:
        raise error(f"{name} = {value} is outside the FMI 2.0 Integer range "
                    f"({FMI2_INTEGER_MIN} to {FMI2_INTEGER_MAX})")
    lo, hi = _bound(variable.min), _bound(variable.max)
    if lo is not None and value < lo:
        raise error(f"{name} = {value} is below its declared minimum {lo}")
    if hi is not None and value > hi:
        raise error(f"{name} = {value} is above its declared maximum {hi}")
    return value
