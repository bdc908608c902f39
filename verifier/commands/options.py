"""Command-line option values that carry units."""

from __future__ import annotations

from ..errors import InputError
from ..units import UnitParseError, parse_quantity


def positive_quantity(text: str, unit: str, option: str) -> float:
    """SI value of ``text`` (e.g. ``"1 ms"``) for ``option``; must be in ``unit`` and > 0."""
    try:
        value = parse_quantity(text, unit)
    except UnitParseError as exc:
        raise InputError(str(exc), field=option) from None
    if not value > 0:
        raise InputError(f"must be positive, got {text!r}", field=option)
    return value
