"""Quantities as a requirement file writes them (``"10 cm"``, ``"110 rpm"``, a bare number
for a dimensionless value): checked at load, converted on demand to the unit of what they
bound, with file:line errors."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any

import pint

from ..units import UnitParseError, parse_quantity, ureg
from ..yamlfile import Node



@dataclass
class Quantity:
    """A quantity as written (``"10 cm"``) and where: converted on demand."""

    text: Any
    path: str
    node: Node = field(repr=False, compare=False)

    def to(self, unit: str, what: str = "") -> float:
        """The value in ``unit`` (pint text); a located error names ``what`` it is for."""
        try:
            value = parse_quantity(self.text, unit)
        except UnitParseError as exc:
            msg = str(exc)
            if what:
                msg += f" for {what}"
            raise self.node.error(self.path, msg) from None
        if not math.isfinite(value):
            raise self.node.error(self.path, f"must be finite, got {self.text!r}")
        return value

    @property
    def unit(self) -> str:
        """The unit as the user wrote it, short form (``cm``, ``deg``, ``rpm``)."""
        return display_unit(self.text)

    def check_value(self):
        """Raise unless the text is a number, with a (known) unit or none: a bare number or
        a dimensionless unit ('%') is the value of a dimensionless quantity; whether it fits
        the signal or parameter is checked when its unit is known."""
        if isinstance(self.text, bool):
            raise self.node.error(self.path, f"expected a number, got {self.text!r}")
        if isinstance(self.text, (int, float)):
            if not math.isfinite(float(self.text)):
                raise self.node.error(self.path, f"must be finite, got {self.text!r}")
            return
        if not re.match(r"^\s*[-+]?(\d|\.\d)", str(self.text)):
            raise self.node.error(self.path, f"not a quantity: '{self.text}' (write a number "
                                  "with its unit, e.g. '10 cm', or a bare number)")
        try:
            q = ureg.Quantity(str(self.text).strip())
        except Exception as exc:
            raise self.node.error(self.path, _pint_message(self.text, exc)) from None
        if not math.isfinite(float(getattr(q, "magnitude", q))):
            raise self.node.error(self.path, f"must be finite, got {self.text!r}")

    def check_quantity(self):
        """Raise unless the text is a number with a (known) unit."""
        if not re.match(r"^\s*[-+]?(\d|\.\d)", str(self.text)):
            raise self.node.error(self.path, f"not a quantity: '{self.text}' (write a number "
                                  "with its unit, e.g. '10 cm')")
        try:
            q = ureg.Quantity(str(self.text).strip())
        except Exception as exc:
            raise self.node.error(self.path, _pint_message(self.text, exc)) from None
        if not isinstance(q, pint.Quantity) or q.unitless:
            raise self.node.error(self.path, f"missing unit in '{self.text}' (e.g. '10 cm')")
        if not math.isfinite(q.magnitude):
            raise self.node.error(self.path, f"must be finite, got {self.text!r}")


def _pint_message(text, exc) -> str:
    if isinstance(exc, pint.errors.UndefinedUnitError):
        return f"unknown unit in '{text}': {exc}"
    return f"not a quantity: '{text}' (write e.g. '10 cm')"


def display_unit(text) -> str:
    """The short unit of the quantity ``text`` (``cm``, ``deg``, ``rpm``; ``1`` for none)."""
    q = ureg.Quantity(str(text).strip())
    unit = f"{q.units:~}"
    return unit.replace(" / ", "/").replace(" * ", "*").replace(" ** ", "^") or "1"



def has_unit(text) -> bool:
    """``text`` is a quantity with a (non-dimensionless) unit."""
    try:
        q = ureg.Quantity(str(text).strip())
    except Exception:
        return False
    return isinstance(q, pint.Quantity) and not q.unitless


def same_dim(a: str, b: str) -> bool:
    """The pint units ``a`` and ``b`` ('' = dimensionless) are of one dimension."""
    return ureg.parse_units(a or "").dimensionality == ureg.parse_units(b or "").dimensionality


def base_text(raw) -> str:
    """The SI base unit of the quantity ``raw``, as pint text."""
    return str(ureg.Quantity(str(raw)).to_base_units().units)
