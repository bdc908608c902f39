"""Physical quantities at the boundaries: parse ``"10 cm"`` to SI and check its dimension,
read an FMU's unit names, convert between units.

One pint registry for the whole tool; everything inside the tool is SI floats. The one way
to read an FMI unit name (``"m/s2"``, ``"N.m"``) is :func:`fmi_unit_to_pint`, the one way to
convert a value or an array is :func:`convert`, the one way to turn an FMI ``BaseUnit``
(SI exponents) into a dimension is :func:`base_unit_dimensions`.

pint and its registry (``pint``, ``ureg`` of this module) are loaded on first use: a run reads
its few plain quantities (``"30 s"``, ``"1 ms"``) and its FMUs' SI exponents from
:mod:`verifier.unit_table`, checked against pint by the tests, and never needs them.
"""

from __future__ import annotations

import math
import re
import sys
from functools import lru_cache

from . import unit_table


def _import_pint():
    """pint without the integrations it sets up at import for optional packages that happen
    to be installed: it imports ``dask.base`` (with jinja2, toolz, psutil, about a third of
    a second of start-up), scipy, uncertainties and babel when it finds them, and the tool
    hands pint none of their types. A package that is not imported yet is hidden while pint
    loads (a ``None`` entry in ``sys.modules`` makes ``import`` and ``find_spec`` treat it
    as absent) and visible again right after, so a campaign still imports dask itself."""
    hidden = [m for m in ("dask", "scipy", "uncertainties", "babel") if m not in sys.modules]
    for m in hidden:
        sys.modules[m] = None  # type: ignore[assignment]
    try:
        import pint
    finally:
        for m in hidden:
            if m in sys.modules and sys.modules[m] is None:
                del sys.modules[m]
    return pint


def _registry(pint):
    # pint's parsed definitions cached on disk (":auto:", the user cache folder): building
    # the registry from its text definitions is most of pint's start-up. The cache is an
    # optimisation only: if it cannot be read or written (read-only home, a file another
    # process is writing), the registry is built from the definitions.
    try:
        ureg = pint.UnitRegistry(autoconvert_offset_to_baseunit=True, cache_folder=":auto:")
    except Exception:
        ureg = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
    # Sensor datasheets count in least significant bits; a count is dimensionless.
    ureg.define("LSB = [] = lsb")
    ureg.define("count = []")
    # "kgf·m" and "g" appear in datasheets; "g" alone means gram in pint, so the
    # standard acceleration of gravity is spelled "g0" (pint: "g_0").
    ureg.define("g0 = 9.80665 m/s^2")
    return ureg


def _lazy(name: str):
    """``pint`` and ``ureg`` of this module, imported and built on first access."""
    glb = globals()
    if "pint" not in glb:
        glb["pint"] = _import_pint()
    if name == "ureg" and "ureg" not in glb:
        glb["ureg"] = _registry(glb["pint"])
    return glb[name]


def __getattr__(name: str):
    # PEP 562: ``units.ureg`` / ``from .units import ureg`` build the registry then
    if name in ("pint", "ureg"):
        return _lazy(name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class UnitParseError(ValueError):
    """The text is not a quantity, or has the wrong dimension. Message is user-facing."""


@lru_cache(maxsize=None)
def _unit(expr: str):
    return _lazy("ureg").parse_units(expr)


#: (type, value, unit) -> SI float of the texts and numbers parsed so far. pint takes about
#: 0.5 ms a quantity, and a campaign sample parses the same few hundred texts (the vehicle,
#: the scenario, the parameters) again; the result is a float, a pure function of the key.
#: Errors are not kept (they are raised again, the same way).
_PARSED: dict[tuple, float] = {}
_PARSED_MAX = 100_000


def parse_quantity(value, unit: str) -> float:
    """Convert ``value`` (``"10 cm"``, ``"30 deg"``) to the SI magnitude of ``unit``.

    ``unit`` is the target expression (``"m"``, ``"rad"``, ``"N*m"``). A bare number is
    accepted only when ``unit`` is dimensionless: every physical quantity must say its unit.
    """
    key = (type(value), value, unit)
    try:
        return _PARSED[key]
    except (KeyError, TypeError):   # TypeError: an unhashable value, refused below
        pass
    si = _parse_quantity(value, unit)
    if len(_PARSED) >= _PARSED_MAX:
        _PARSED.clear()
    _PARSED[key] = si
    return si


def _parse_quantity(value, unit: str) -> float:
    if isinstance(value, str):
        si = unit_table.si_value(value, unit)
        if si is not None and math.isfinite(si):
            return si
    pint, ureg = _lazy("pint"), _lazy("ureg")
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


#: FMI unit names whose spelling pint does not read as is
_FMI_ALIASES = {"1": "", "-": "", "N.m": "N*m", "N.m.s/rad": "N*m*s/rad", "kg.m2": "kg*m^2",
                "degC": "degC", "LSB": "LSB"}


@lru_cache(maxsize=None)
def fmi_unit_to_pint(name: str | None) -> str:
    """Pint text of the FMI unit name ``name``: ``"m/s2"`` -> ``"m/s^2"``, ``"N.m"`` ->
    ``"N*m"``; ``"1"``, ``""`` and ``None`` -> ``""`` (dimensionless). Pint text passes
    through unchanged. Raises pint's UndefinedUnitError for a unit pint cannot read."""
    if not name:
        return ""
    if name in _FMI_ALIASES:
        return _FMI_ALIASES[name]
    text = re.sub(r"(?<=[A-Za-z0-9)])\.(?=[A-Za-z(])", "*", name)
    text = re.sub(r"(?<=[A-Za-z])(-?\d+)", r"^\1", text)
    _unit(text)  # raise early if pint cannot read it
    return text


def convert(value, src: str | None, dst: str | None):
    """``value`` (a number or a numpy array) given in unit ``src``, expressed in ``dst``.

    Both are FMI unit names or pint text (``""``/``None``: dimensionless). Raises pint's
    DimensionalityError when the two are not of one dimension. An offset unit (degC) is
    converted with its offset."""
    a, b = fmi_unit_to_pint(src) or "dimensionless", fmi_unit_to_pint(dst) or "dimensionless"
    if a == b:
        return value
    return _lazy("ureg").Quantity(value, _unit(a)).to(_unit(b)).magnitude


def base_unit_dimensions(exponents) -> dict[str, int]:
    """Pint dimensionality (``{"[length]": 1, "[time]": -1}``) of an FMI ``BaseUnit`` given
    by its exponents of kg, m, s, A, K, mol, cd in that order (from
    :data:`verifier.unit_table.DIMENSION_NAMES`, pint's names, without building pint's
    registry)."""
    return unit_table.dimensions(exponents)


def _dim(d) -> str:
    s = str(d)
    return "dimensionless" if s == "dimensionless" else s
