"""One typed record per FMU variable, built from fmpy's ``ModelDescription``.

FMI 2.0 lets a variable take its unit, display unit, min, max and nominal from a
``<SimpleType>`` of ``<TypeDefinitions>`` (``declaredType``); the variable's own attributes
override the type's (FMI 2.0, section 2.2.3). The Modelica Reference FMUs do this
(BouncingBall's ``h`` is in ``m`` through ``Position``). Resolving it once here means the
master's unit checks, the log schema and the requirement catalogue all see the same unit -
never the type's name in place of a unit, never a missing unit.

This is the one reader of a model description: :func:`read_variables` takes an FMU file,
an unpacked FMU folder or the ``modelDescription.xml`` text, and fmpy parses it.
"""

from __future__ import annotations

import io
import zipfile
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from ..errors import ToolError

#: the exponents of an FMI 2.0 ``BaseUnit``, in this order
BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


@dataclass(frozen=True)
class UnitDefinition:
    """An FMI 2.0 ``<Unit>``: SI value = ``factor`` * value + ``offset``; ``exponents`` of
    :data:`BASE_UNITS`, or None when the unit has no ``BaseUnit`` (allowed by FMI 2.0)."""

    name: str
    exponents: tuple[int, ...] | None
    factor: float = 1.0
    offset: float = 0.0

    def to_si(self, value: float) -> float:
        """``value`` in this unit converted to SI: ``factor * value + offset``."""
        return self.factor * value + self.offset


def unit_definitions(md) -> dict[str, UnitDefinition]:
    """Name -> :class:`UnitDefinition` of fmpy ``ModelDescription`` md."""
    out = {}
    for u in md.unitDefinitions:
        b = u.baseUnit
        out[u.name] = UnitDefinition(
            u.name, tuple(int(getattr(b, k) or 0) for k in BASE_UNITS) if b else None,
            float(b.factor) if b else 1.0, float(b.offset) if b else 0.0)
    return out


@dataclass(frozen=True)
class VariableRecord:
    """A ScalarVariable with its type definition applied.

    ``unit`` / ``display_unit``: FMI unit names (``None`` when neither the variable nor its
    declared type gives one); ``min``, ``max``, ``nominal``: floats or None, in ``unit``;
    ``declared_type``: the SimpleType's name or None. ``start`` is fmpy's text.
    ``unit_definition``: the model description's definition of ``unit`` (None when it
    defines none).
    """

    name: str
    valueReference: int
    type: str
    causality: str
    variability: str
    initial: str | None
    unit: str | None
    display_unit: str | None
    min: float | None
    max: float | None
    nominal: float | None
    start: str | None
    description: str | None
    declared_type: str | None
    unit_definition: UnitDefinition | None = None

    # fmpy's spelling, so code written against fmpy's ScalarVariable keeps working
    @property
    def displayUnit(self) -> str | None:
        return self.display_unit

    @property
    def declaredType(self) -> str | None:
        return self.declared_type


def _number(text) -> float | None:
    if text is None or text == "":
        return None
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def variable_record(sv, units: dict[str, UnitDefinition] | None = None) -> VariableRecord:
    """The record of fmpy ScalarVariable ``sv`` (its own attributes first, then its type's);
    ``units``: the model's :func:`unit_definitions`."""
    dt = getattr(sv, "declaredType", None)

    def attr(name):
        own = getattr(sv, name, None)
        if own not in (None, ""):
            return own
        return getattr(dt, name, None) if dt is not None else None

    real = sv.type == "Real"
    unit = attr("unit") if real else None
    return VariableRecord(
        name=sv.name, valueReference=sv.valueReference, type=sv.type, causality=sv.causality,
        variability=sv.variability, initial=sv.initial,
        unit=unit,
        display_unit=attr("displayUnit") if real else None,
        min=_number(attr("min")), max=_number(attr("max")),
        nominal=_number(attr("nominal")) if real else None,
        start=sv.start, description=sv.description,
        declared_type=dt.name if dt is not None else None,
        unit_definition=(units or {}).get(unit) if unit else None)


def variable_records(md) -> dict[str, VariableRecord]:
    """Name -> :class:`VariableRecord` of every variable of fmpy ``ModelDescription`` md."""
    units = unit_definitions(md)
    return {sv.name: variable_record(sv, units) for sv in md.modelVariables}


def read_model_description(source: str | Path | bytes, what: str | None = None):
    """fmpy's ``ModelDescription`` of an FMU file, an unpacked FMU folder, or the text of a
    ``modelDescription.xml`` (bytes). Raises :class:`ToolError` naming ``what`` (default:
    the path) when it cannot be read."""
    from fmpy import read_model_description as fmpy_read

    if isinstance(source, (bytes, bytearray)):
        # fmpy reads a file, a folder or a zip: the text goes in a zip held in memory
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w") as z:
            z.writestr("modelDescription.xml", bytes(source))
        buf.seek(0)
        source, label = buf, what or "modelDescription.xml"
    else:
        source, label = str(source), what or str(source)
    try:
        return fmpy_read(source, validate=False)
    except Exception as exc:  # fmpy raises assorted errors for broken archives/XML
        raise ToolError(f"the model description of {label} cannot be read: {exc}") from None


def read_variables(source: str | Path | bytes, what: str | None = None
                   ) -> dict[str, VariableRecord]:
    """Name -> :class:`VariableRecord` of the FMU at ``source`` (see
    :func:`read_model_description`); an FMU file is read once per file version."""
    if isinstance(source, (bytes, bytearray)):
        return variable_records(read_model_description(source, what))
    path = Path(source)
    return dict(_cached(str(path), path.stat().st_mtime_ns))


@lru_cache(maxsize=32)
def _cached(path: str, mtime_ns: int) -> dict[str, VariableRecord]:
    return variable_records(read_model_description(path))
