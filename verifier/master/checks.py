"""Validation and parameters of a run, before anything is instantiated: connections (names,
causality, types, units and the unit conversion of each route), FMU capabilities, and the
parameter values of every component (SSV < model values < scenario < overrides), each
checked against its FMU variable with its unit."""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

from ..errors import InputError, ToolError
from ..names import did_you_mean
from ..scenario import Scenario, override_value, scenario_parameters
from ..system.model import SystemStructure
from ..units import base_unit_dimensions
from .fmu import FMUInstance, settable_before_initialization
from .limits import check_representable
from .plan import TYPES

def _unit_def(inst: FMUInstance, system: SystemStructure, name: str | None):
    """(factor, offset, dimension tuple) of unit ``name`` or None if unknown."""
    if not name:
        return None
    u = inst.units.get(name)
    if u is not None:
        if u.exponents is None:
            return 1.0, 0.0, (0,) * 7
        return u.factor, u.offset, u.exponents[:7]   # rad is dimensionless, as in SI
    su = system.units.get(name)
    if su is not None:
        return su.factor, su.offset, su.dimension()
    return None


def check_connections(system: SystemStructure, insts: dict[str, FMUInstance]):
    """Validated connections: list of (conn, src var, dst var, factor, offset)."""
    out = []
    for comp in system.components.values():
        inst = insts[comp.name]
        for con in comp.connectors.values():
            v = inst.variables.get(con.name)
            if v is None:
                raise InputError(f"ssd:Connector '{con.name}' of component '{comp.name}': "
                                 f"{inst.path.name} has no such variable"
                                 f"{did_you_mean(con.name, inst.variables)}",
                                 file=_file(con.where), line=_line(con.where))
            if con.type and con.type != v.type:
                raise InputError(f"ssd:Connector '{con.name}' of component '{comp.name}': type "
                                 f"{con.type} but the FMU variable is {v.type}",
                                 file=_file(con.where), line=_line(con.where))
            if con.unit and con.unit != (v.unit or "") and v.type == "Real":
                # the connector describes the FMU's variable: another unit name is only
                # accepted when it is the same unit (same dimension, factor and offset)
                cu = _unit_def(inst, system, con.unit)
                vu = _unit_def(inst, system, v.unit) if v.unit else (1.0, 0.0, (0,) * 7)
                if cu is None or vu is None or cu != vu:
                    raise InputError(f"ssd:Connector '{con.name}' of component '{comp.name}': "
                                     f"unit '{con.unit}' contradicts the FMU, whose variable "
                                     f"is in '{v.unit or '1'}'",
                                     file=_file(con.where), line=_line(con.where))
    fed: dict[str, str] = {}
    for c in system.connections:
        def err(msg, c=c):
            return InputError(f"ssd:Connection {c.start} -> {c.end}: {msg}",
                              file=_file(c.where), line=_line(c.where))
        src_inst, dst_inst = insts[c.start_element], insts[c.end_element]
        sv = src_inst.variables.get(c.start_connector)
        if sv is None:
            raise err(f"component '{c.start_element}' has no variable '{c.start_connector}'"
                      f"{did_you_mean(c.start_connector, src_inst.variables)}")
        dv = dst_inst.variables.get(c.end_connector)
        if dv is None:
            raise err(f"component '{c.end_element}' has no variable '{c.end_connector}'"
                      f"{did_you_mean(c.end_connector, dst_inst.variables)}")
        if sv.causality != "output":
            raise err(f"the start {c.start} is a {sv.causality}, not an output")
        if dv.causality != "input":
            raise err(f"the end {c.end} is a {dv.causality}, not an input")
        if sv.type not in TYPES or dv.type not in TYPES:
            raise err(f"only Real, Integer and Boolean connections are supported "
                      f"({sv.type} -> {dv.type})")
        if sv.type != dv.type:
            raise err(f"type mismatch: {c.start} is {sv.type}, {c.end} is {dv.type}")
        if c.end in fed:
            raise err(f"{c.end} is already fed by {fed[c.end]}")
        fed[c.end] = c.start
        factor, offset = c.factor, c.offset
        if (factor != 1.0 or offset != 0.0) and sv.type != "Real":
            raise err("a linear transformation needs Real connectors")
        if sv.type == "Real" and (sv.unit or dv.unit) and sv.unit != dv.unit:
            su = _unit_def(src_inst, system, sv.unit)
            du = _unit_def(dst_inst, system, dv.unit)
            if su is not None and du is not None:
                if su[2] != du[2]:
                    raise err(f"unit mismatch: {sv.unit} -> {dv.unit} (different dimensions)")
                if not c.suppress_unit_conversion:
                    # y_dst = ((factor x + offset) * f_s + o_s - o_d) / f_d; a difference
                    # (FMI 2.0 relativeQuantity="true") takes no unit offset:
                    # 10 degC of it is 10 K
                    f = su[0] / du[0]
                    shift = 0.0 if sv.relative_quantity or dv.relative_quantity else \
                        (su[1] - du[1]) / du[0]
                    factor, offset = factor * f, offset * f + shift
            elif sv.unit and dv.unit:
                raise err(f"unit mismatch: {sv.unit} -> {dv.unit} (unit not defined)")
        out.append((c, sv, dv, factor, offset))
    return out


def _file(where: str) -> str | None:
    return where.rsplit(":", 1)[0] if where else None


def _line(where: str) -> int | None:
    try:
        return int(where.rsplit(":", 1)[1]) if where else None
    except (IndexError, ValueError):
        return None


def _dims_of(inst: FMUInstance, system: SystemStructure, unit: str | None):
    u = _unit_def(inst, system, unit)
    if u is None:
        return None
    return dict(_dimensions(tuple(u[2])))   # a copy: callers may keep it


@lru_cache(maxsize=256)
def _dimensions(exponents: tuple) -> dict:
    # a run asks for it about 500 times, with a handful of distinct exponent tuples
    return base_unit_dimensions(exponents)


def _coerce(name: str, v, value, dims, inst, system, error) -> Any:
    """Value of override ``name`` in the FMU variable's own unit and type."""
    if not settable_before_initialization(v):
        raise error(f"{name} is {_a(v.causality)} ({v.variability}, initial "
                    f"{v.initial or 'default'}); only parameters, inputs and start values "
                    "(initial exact or approx) can be set")
    if v.type == "Boolean":
        if not isinstance(value, bool):
            raise error(f"{name} is Boolean; write true or false, got {value!r}")
        return value
    if isinstance(value, bool):
        raise error(f"{name} is {v.type}; got the boolean {value!r}")
    if v.type == "Integer":
        if dims or not float(value).is_integer():
            raise error(f"{name} is an Integer; got {value!r}")
        return int(value)
    if v.type != "Real":
        raise error(f"{name} is a {v.type} variable; only Real, Integer and Boolean can be set")
    unit = v.unit
    want = _dims_of(inst, system, unit) if unit else None
    got = dims or {}
    if want is None and unit not in (None, "1", "") and dims:
        raise error(f"cannot check the unit of {name}: '{unit}' is not defined by the FMU")
    if want is not None and got != want:
        if not got:
            raise error(f"missing unit: {name} is in {unit}; write e.g. '{value} {unit.replace('.', '*')}'")
        raise error(f"wrong dimension for {name} (in {unit}): got {_fmt_dims(got)}, "
                    f"expected {_fmt_dims(want)}")
    ud = _unit_def(inst, system, unit)
    value = float(value)
    if not math.isfinite(value):
        raise error(f"{name} must be a finite number, got {value!r}")
    if ud is not None and dims is not None:
        value = (value - ud[1]) / ud[0]
    return value


def _fmt_dims(d: dict) -> str:
    return " ".join(f"{k}^{v}" if v != 1 else k for k, v in sorted(d.items())) or "1"


def check_capabilities(insts: dict[str, FMUInstance]) -> None:
    """Refuses two components of one FMU that declares canBeInstantiatedOnlyOncePerProcess,
    naming the file and line of the second."""
    by_model: dict[str, list[str]] = {}
    for name, inst in insts.items():
        by_model.setdefault(inst.cs.modelIdentifier, []).append(name)
    for model, users in by_model.items():
        if len(users) > 1 and insts[users[0]].cs.canBeInstantiatedOnlyOncePerProcess:
            raise InputError(f"components {', '.join(users)} use {model}, which declares "
                             "canBeInstantiatedOnlyOncePerProcess", file=_file(insts[users[1]]
                                                                              .where),
                             line=_line(insts[users[1]].where))


def collect_parameters(system, insts, scenario: Scenario, overrides, model_values=None,
                       implicit: bool = True):
    """component -> {variable: value in FMU units}, in precedence: SSV of the SSP <
    ``model_values`` (``component.variable`` -> value in the FMU's unit, e.g. the closed loop's
    parameters for another vehicle or design) < scenario fields (setpoint, push, initial
    state, seed; only when a scenario was given, else the SSP's values stand) <
    scenario.parameters < overrides."""
    values: dict[str, dict[str, Any]] = {name: {} for name in insts}
    sources = (_ssv_values(system, insts), _model_values(system, insts, model_values),
               _scenario_field_values(system, insts, scenario, implicit),
               ((key, value, scenario.parameter_dims.get(key),
                 lambda m, key=key: scenario.parameter_error(key, m))
                for key, value in scenario.parameters.items()),
               _override_values(overrides))
    for source in sources:   # in precedence order: a later value replaces an earlier one
        for key, value, dims, error in source:
            comp, _, var = key.partition(".")
            if comp not in insts:
                raise error(f"unknown component '{comp}'{did_you_mean(comp, insts)} "
                            f"(components: {', '.join(insts)})")
            inst = insts[comp]
            v = inst.variables.get(var)
            if v is None:
                raise error(f"component {comp} has no variable '{var}'"
                            f"{did_you_mean(var, inst.variables)}")
            values[comp][var] = check_representable(
                key, v, _coerce(key, v, value, dims, inst, system, error), error)
    return values


def _ssv_values(system, insts):
    """(key, SI value, dimension, error) of the SSP's parameter values."""
    for comp in system.components.values():
        for p in comp.parameters.values():
            def err(msg, p=p):
                return InputError(f"ssv:Parameter '{p.name}': {msg}", file=_file(p.where),
                                  line=_line(p.where))
            v = insts[comp.name].variables.get(p.name)
            if v is None:
                system.warnings.append(f"{p.where}: parameter '{p.name}' is not a variable of "
                                       f"{comp.name}; ignored (SSP 1.0)")
                continue
            value, dims = p.value, None
            if p.type == "Real" and p.unit and v.unit and p.unit != v.unit:
                src = _unit_def(insts[comp.name], system, p.unit)
                if src is None:
                    raise err(f"unit '{p.unit}' is not defined")
                value = src[0] * value + src[1]   # to SI
                dims = _dims_of(insts[comp.name], system, p.unit) or {}
            elif p.type == "Real" and v.unit:
                # already in the variable's unit
                value = _to_si(insts[comp.name], system, v.unit, value)
                dims = _dims_of(insts[comp.name], system, v.unit)
            yield f"{comp.name}.{p.name}", value, dims, err


def _model_values(system, insts, model_values):
    """(key, SI value, dimension, error) of values in the FMU variables' units."""
    for key, value in (model_values or {}).items():
        comp, _, var = key.partition(".")
        v = insts[comp].variables.get(var)
        if v is None:
            continue
        dims = _dims_of(insts[comp], system, v.unit) if v.type == "Real" else None
        value = _to_si(insts[comp], system, v.unit, value) if v.type == "Real" else value
        yield key, value, dims, lambda m: InputError(m, field="vehicle/design")


def _scenario_field_values(system, insts, scenario: Scenario, implicit: bool):
    """(key, SI value, dimension, error) of the scenario's setpoint, push, initial state and
    seed (``implicit``: a scenario was given; each field must have a target)."""
    if not implicit:
        return
    derived = scenario_parameters(Scenario(setpoint=scenario.setpoint, push=scenario.push,
                                           initial_state=scenario.initial_state,
                                           seed=scenario.seed))
    from .scenario_fields import check_consumed
    check_consumed(scenario, derived, insts)
    for key, value in derived.items():
        comp, _, var = key.partition(".")
        if comp not in insts:
            continue  # a foreign system: fields left at their defaults have no target
        v = insts[comp].variables.get(var)
        if v is None:
            raise ToolError(f"{insts[comp].path.name} has no parameter '{var}' needed for the "
                            "scenario (FMUs and tool out of step: rebuild with verify build)")
        dims = _dims_of(insts[comp], system, v.unit) if v.type == "Real" else None
        yield key, value, dims, lambda m: ToolError(m)


def _override_values(overrides):
    """(key, SI value, dimension, error) of the caller's overrides (numbers, booleans or
    quantity text)."""
    for key, raw in (overrides or {}).items():
        def err(msg, key=key):
            return InputError(msg, field=key)
        if "." not in key:
            raise err(f"parameter '{key}' must be 'component.variable'")
        try:
            value, dims = override_value(raw)
        except ValueError as exc:
            raise err(str(exc)) from None
        yield key, value, dims, err


def _to_si(inst, system, unit, value):
    ud = _unit_def(inst, system, unit)
    return ud[0] * value + ud[1] if ud is not None else value


def _a(word: str) -> str:
    return ("an " if word[:1] in "aeiou" else "a ") + word
