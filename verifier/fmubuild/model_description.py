"""Write the FMI 2.0 ``modelDescription.xml`` of a :class:`~verifier.fmubuild.spec.ModelSpec`.

The text is deterministic (no date, fixed attribute order, floats as shortest round-trip
``repr``) so that identical inputs give byte-identical FMUs. ``ModelStructure`` always carries
an explicit ``dependencies`` attribute (an empty string when an unknown depends on nothing):
a missing attribute would mean "depends on everything" and make masters see false loops.
"""

from __future__ import annotations

from xml.sax.saxutils import quoteattr

from .fmi_units import BASE, UNITS
from .identity import GENERATION_TOOL
from .spec import ModelSpec, Variable

#: CoSimulation capability flags (FMI 2.0, section 4.3.1), in the order written.
CAPABILITIES = (
    ("needsExecutionTool", "false"),
    ("canHandleVariableCommunicationStepSize", "true"),
    ("canInterpolateInputs", "false"),
    ("maxOutputDerivativeOrder", "0"),
    ("canRunAsynchronuously", "false"),
    ("canBeInstantiatedOnlyOncePerProcess", "false"),
    # The glue allocates through the importer's allocateMemory/freeMemory callbacks.
    ("canNotUseMemoryManagementFunctions", "false"),
    ("canGetAndSetFMUstate", "true"),
    ("canSerializeFMUstate", "true"),
    ("providesDirectionalDerivative", "false"),
)


def fmt_value(value) -> str:
    """XML text of a start/min/max value: ``true``/``false``, integers, shortest floats."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    text = repr(float(value))
    return text


def _attrs(pairs) -> str:
    return "".join(f" {k}={quoteattr(str(v))}" for k, v in pairs if v is not None)


def _units_used(spec: ModelSpec) -> list[str]:
    used = sorted({v.unit for v in spec.variables if v.unit})
    return used


def _scalar_variable(spec: ModelSpec, v: Variable) -> list[str]:
    head = _attrs([
        ("name", v.name), ("valueReference", spec.value_reference(v.name)),
        ("description", v.description), ("causality", v.causality),
        ("variability", v.variability), ("initial", v.initial),
    ])
    type_attrs = []
    if v.type == "Real":
        type_attrs.append(("unit", v.unit))
        if v.derivative_of:
            type_attrs.append(("derivative", spec.index_of(v.derivative_of)))
    # the bounds the glue enforces, strict ones as the next representable value
    if v.declared_min is not None:
        type_attrs.append(("min", fmt_value(v.declared_min)))
    if v.declared_max is not None:
        type_attrs.append(("max", fmt_value(v.declared_max)))
    if v.start is not None:
        type_attrs.append(("start", fmt_value(v.start)))
    index = spec.index_of(v.name)
    return [f"    <!-- index {index} -->",
            f"    <ScalarVariable{head}>",
            f"      <{v.type}{_attrs(type_attrs)}/>",
            "    </ScalarVariable>"]


def _unknown(spec: ModelSpec, name: str, deps: tuple[str, ...]) -> str:
    indices = sorted({spec.index_of(d) for d in deps})
    return (f'      <Unknown index="{spec.index_of(name)}" '
            f'dependencies="{" ".join(str(i) for i in indices)}"/>')


def initial_unknowns(spec: ModelSpec) -> list[Variable]:
    """Outputs, states and derivatives computed in initialization mode (FMI 2.0, 2.2.8)."""
    names = {v.name for v in spec.variables if v.causality == "output"
             and v.initial in ("calculated", "approx")}
    for der in (v for v in spec.variables if v.derivative_of):
        for var in (der, spec.variable(der.derivative_of)):
            if var.initial in ("calculated", "approx"):
                names.add(var.name)
    return [v for v in spec.variables if v.name in names]


def model_description_xml(spec: ModelSpec, guid: str, source_files: list[str]) -> str:
    """The complete modelDescription.xml text."""
    spec.check()
    lines = ['<?xml version="1.0" encoding="UTF-8"?>']
    lines.append("<fmiModelDescription" + _attrs([
        ("fmiVersion", "2.0"), ("modelName", spec.model_name), ("guid", guid),
        ("description", spec.description), ("version", spec.version),
        ("generationTool", GENERATION_TOOL), ("variableNamingConvention", "flat"),
        ("numberOfEventIndicators", 0),
    ]) + ">")
    lines.append("  <CoSimulation" + _attrs([("modelIdentifier", spec.model_identifier),
                                             *CAPABILITIES]) + ">")
    lines.append("    <SourceFiles>")
    lines += [f"      <File name={quoteattr(name)}/>" for name in source_files]
    lines.append("    </SourceFiles>")
    lines.append("  </CoSimulation>")

    lines.append("  <UnitDefinitions>")
    for name in _units_used(spec):
        unit = UNITS[name]
        if unit.exponents is None:
            lines.append(f"    <Unit name={quoteattr(name)}/>")
            continue
        base = [(k, unit.exponents[k]) for k in BASE if unit.exponents.get(k)]
        if unit.factor != 1.0:
            base.append(("factor", fmt_value(unit.factor)))
        if unit.offset != 0.0:
            base.append(("offset", fmt_value(unit.offset)))
        lines.append(f"    <Unit name={quoteattr(name)}>")
        lines.append(f"      <BaseUnit{_attrs(base)}/>")
        lines.append("    </Unit>")
    lines.append("  </UnitDefinitions>")

    lines.append("  <LogCategories>")
    lines += [f"    <Category{_attrs([('name', n), ('description', d)])}/>"
              for n, d in spec.log_categories]
    lines.append("  </LogCategories>")
    lines.append("  <DefaultExperiment" + _attrs([
        ("startTime", "0.0"), ("stopTime", fmt_value(spec.default_stop_time)),
        ("stepSize", fmt_value(spec.default_step))]) + "/>")

    lines.append("  <ModelVariables>")
    for v in spec.variables:
        lines += _scalar_variable(spec, v)
    lines.append("  </ModelVariables>")

    lines.append("  <ModelStructure>")
    outputs = [v for v in spec.variables if v.causality == "output"]
    if outputs:
        lines.append("    <Outputs>")
        lines += [_unknown(spec, v.name, v.depends or ()) for v in outputs]
        lines.append("    </Outputs>")
    derivatives = [v for v in spec.variables if v.derivative_of]
    if derivatives:
        lines.append("    <Derivatives>")
        lines += [_unknown(spec, v.name, v.depends or ()) for v in derivatives]
        lines.append("    </Derivatives>")
    init = initial_unknowns(spec)
    if init:
        lines.append("    <InitialUnknowns>")
        lines += [_unknown(spec, v.name, v.initial_depends or ()) for v in init]
        lines.append("    </InitialUnknowns>")
    lines.append("  </ModelStructure>")
    lines.append("</fmiModelDescription>")
    return "\n".join(lines) + "\n"
