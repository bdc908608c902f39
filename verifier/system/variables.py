"""One typed record per FMU variable, built by the model-description reader
(:mod:`verifier.system.fmu_description`).

FMI 2.0 lets a variable take its unit, display unit, min, max and nominal from a
``<SimpleType>`` of ``<TypeDefinitions>`` (``declaredType``); the variable's own attributes
override the type's (FMI 2.0, section 2.2.3). The Modelica Reference FMUs do this
(BouncingBall's ``h`` is in ``m`` through ``Position``). Resolving it once here means the
master's unit checks, the log schema and the requirement catalogue all see the same unit -
never the type's name in place of a unit, never a missing unit.

:func:`read_variables` and :func:`read_model_description` take an FMU file, an unpacked FMU
folder or the ``modelDescription.xml`` text; :mod:`verifier.system.fmu_description` parses
it (the master reads the same, cached, description).
"""

from __future__ import annotations

from dataclasses import dataclass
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
    """Name -> :class:`UnitDefinition` of model description ``md``
    (:class:`verifier.system.fmu_description.ModelDescription`)."""
    return dict(md.units)


@dataclass(frozen=True)
class VariableRecord:
    """A ScalarVariable with its type definition applied.

    ``unit`` / ``display_unit``: FMI unit names (``None`` when neither the variable nor its
    declared type gives one); ``min``, ``max``, ``nominal``: floats or None, in ``unit``;
    ``declared_type``: the SimpleType's name or None. ``start`` is the attribute's text.
    ``unit_definition``: the model description's definition of ``unit`` (None when it
    defines none). ``relative_quantity``: FMI 2.0's ``relativeQuantity`` of a Real (its own
    or its declared type's): the value is a difference, so a unit's ``offset`` does not
    apply to it (10 degC of it is 10 K, not 283.15 K).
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
    relative_quantity: bool = False

    # FMI's (and fmpy's) spelling, so code written against fmpy's ScalarVariable keeps working
    @property
    def displayUnit(self) -> str | None:
        return self.display_unit

    @property
    def declaredType(self) -> str | None:
        return self.declared_type


def variable_records(md) -> dict[str, VariableRecord]:
    """Name -> :class:`VariableRecord` of every variable of model description ``md``
    (:class:`verifier.system.fmu_description.ModelDescription`)."""
    return dict(md.variables)


def read_model_description(source: str | Path | bytes, what: str | None = None):
    """The :class:`~verifier.system.fmu_description.ModelDescription` of an FMU file, an
    unpacked FMU folder, or the text of a ``modelDescription.xml`` (bytes). Raises
    :class:`ToolError` naming ``what`` (default: the path) when it cannot be read."""
    from .fmu_description import DescriptionError, describe, parse_description

    label = what or ("modelDescription.xml" if isinstance(source, (bytes, bytearray))
                     else str(source))
    try:
        if isinstance(source, (bytes, bytearray)):
            return parse_description(bytes(source))
        return describe(source)
    except (DescriptionError, OSError) as exc:
        raise ToolError(f"the model description of {label} cannot be read: {exc}") from None


def read_variables(source: str | Path | bytes, what: str | None = None
                   ) -> dict[str, VariableRecord]:
    """Name -> :class:`VariableRecord` of the FMU at ``source`` (see
    :func:`read_model_description`); an FMU file is read once per content."""
    return dict(read_model_description(source, what).variables)
