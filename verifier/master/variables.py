"""One typed record per FMU variable, built from fmpy's ``ModelDescription``.

FMI 2.0 lets a variable take its unit, display unit, min, max and nominal from a
``<SimpleType>`` of ``<TypeDefinitions>`` (``declaredType``); the variable's own attributes
override the type's (FMI 2.0, section 2.2.3). The Modelica Reference FMUs do this
(BouncingBall's ``h`` is in ``m`` through ``Position``). Resolving it once here means the
master's unit checks, the log schema and the requirement catalogue all see the same unit -
never the type's name in place of a unit, never a missing unit.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class VariableRecord:
    """A ScalarVariable with its type definition applied.

    ``unit`` / ``display_unit``: FMI unit names (``None`` when neither the variable nor its
    declared type gives one); ``min``, ``max``, ``nominal``: floats or None, in ``unit``;
    ``declared_type``: the SimpleType's name or None. ``start`` is fmpy's text.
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


def variable_record(sv) -> VariableRecord:
    """The record of fmpy ScalarVariable ``sv`` (its own attributes first, then its type's)."""
    dt = getattr(sv, "declaredType", None)

    def attr(name):
        own = getattr(sv, name, None)
        if own not in (None, ""):
            return own
        return getattr(dt, name, None) if dt is not None else None

    real = sv.type == "Real"
    return VariableRecord(
        name=sv.name, valueReference=sv.valueReference, type=sv.type, causality=sv.causality,
        variability=sv.variability, initial=sv.initial,
        unit=attr("unit") if real else None,
        display_unit=attr("displayUnit") if real else None,
        min=_number(attr("min")), max=_number(attr("max")),
        nominal=_number(attr("nominal")) if real else None,
        start=sv.start, description=sv.description,
        declared_type=dt.name if dt is not None else None)


def variable_records(md) -> dict[str, VariableRecord]:
    """Name -> :class:`VariableRecord` of every variable of fmpy ``ModelDescription`` md."""
    return {sv.name: variable_record(sv) for sv in md.modelVariables}
