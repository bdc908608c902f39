"""Physical quantities at the boundaries: parse ``"10 cm"`` to SI and check its dimension.

One pint registry for the whole tool; everything inside the tool is SI floats.
"""

from __future__ import annotations

import math
from functools import lru_cache

import pint

def _registry() -> pint.UnitRegistry:
    # pint's parsed definitions cached on disk (":auto:", the user cache folder): building
    # the registry from its text definitions is most of the tool's start-up. The cache is
    # an optimisation only: if it cannot be read or written (read-only home, a file another
    # process is writing), the registry is built from the definitions.
    try:
        return pint.UnitRegistry(autoconvert_offset_to_baseunit=True, cache_folder=":auto:")
    except Exception:
        return pint.UnitRegistry(autoconvert_offset_to_baseunit=True)


ureg = _registry()
# Sensor datasheets count in least significant bits; a count is dimensionless.
ureg.define("LSB = [] = lsb")
ureg.define("count = []")
# "kgf·m" and "g" appear in datasheets; "g" alone means gram in pint, so the
# standard acceleration of gravity is spelled "g0" (pint: "g_0").
ureg.define("g0 = 9.80665 m/s^2")


class UnitParseError(ValueError):
    """The text is not a quantity, or has the wrong dimension. Message is user-facing."""


@lru_cache(maxsize=None)
def _unit(expr: str) -> pint.Unit:
    return ureg.parse_units(expr)


def parse_quantity(value, unit: str) -> float:
    """Convert ``value`` (``"10 cm"``, ``"30 deg"``) to the SI magnitude of ``unit``.

    ``unit`` is the target expression (``"m"``, ``"rad"``, ``"N*m"``). A bare number is
    accepted only when ``unit`` is dimensionless: every physical quantity must say its unit.
    """
    target = _unit(unit)
    if isinstance(value, bool):
        raise UnitParseError(f"expected a quantity in {unit}, got {value!r}")
    if isinstance(value, (int, float)):
        if target.dimensionless:
            if not math.isfinite(float(value)):
                raise UnitParseError(f"must be finite, got {value!r}")
            return float(value) * ureg.Quantity(1, target).to_base_units().magnitude
        raise UnitParseError(f"missing unit: write e.g. '{value} {unit}'")
    if not isinstance(value, str) or not value.strip():
        raise UnitParseError(f"expected a quantity such as '1 {unit}', got {value!r}")
    if "=" in value:  # pint would evaluate "1 kg=2" to something; it is a typo
        raise UnitParseError(f"not a quantity: '{value}'")
    try:
        q = ureg.Quantity(value.strip())
    except (pint.errors.UndefinedUnitError, pint.errors.DefinitionSyntaxError) as exc:
        raise UnitParseError(f"unknown unit in '{value}': {exc}") from None
    except Exception:  # pint raises assorted parser errors for garbage text
        raise UnitParseError(f"not a quantity: '{value}'") from None
    if not isinstance(q, pint.Quantity):
        q = ureg.Quantity(q)
    if q.dimensionality != target.dimensionality:
        raise UnitParseError(
            f"wrong dimension: '{value}' is {_dim(q.dimensionality)}, expected {unit} "
            f"({_dim(target.dimensionality)})")
    si = float(q.to(target).magnitude)
    if not math.isfinite(si):
        raise UnitParseError(f"must be finite, got '{value}'")
    return si


def to_si(magnitude: float, unit: str) -> float:
    """SI value of ``magnitude`` expressed in ``unit``."""
    return float(ureg.Quantity(magnitude, _unit(unit)).to_base_units().magnitude)


def from_si(value: float, unit: str) -> float:
    """Express the SI ``value`` in ``unit`` (e.g. for reports: rad -> deg)."""
    base = ureg.Quantity(1.0, _unit(unit)).to_base_units()
    return float(value / base.magnitude)


def same_dimension(a: str, b: str) -> bool:
    return _unit(a).dimensionality == _unit(b).dimensionality


def _dim(d) -> str:
    s = str(d)
    return "dimensionless" if s == "dimensionless" else s
