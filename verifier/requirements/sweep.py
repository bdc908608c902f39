"""Sweeps (``sweep:``) and capability searches (``search:``) of a requirement file: which
scenario paths can vary and in which unit, the grid of points (every point parsed before
any run starts), the search bracket, and the scenario of one point."""

from __future__ import annotations

import copy
import itertools
import math
from dataclasses import dataclass, replace
from typing import Any

from ..errors import InputError
from ..scenario import SETPOINT_KINDS, STATE_UNITS, Scenario, parse_scenario
from ..units import convert, ureg
from ..yamlfile import Node
from .quantities import Quantity, base_text, display_unit



@dataclass
class Axis:
    """One swept scenario parameter: dotted ``path`` in the scenario block, values as
    quantity text in the unit the file used (``"5 deg"``) and in SI."""

    path: str
    texts: list[Any]
    values: list[float]
    unit: str


@dataclass
class Search:
    parameter: str
    low: float
    high: float
    resolution: float
    minimum: float
    unit: str                    #: display unit (from 'minimum')
    unit_text: str               #: unit used to write trial values back into the scenario
    requirements: list[str] | None
    text: str
    source: str
    line: int | None


def parameter_unit(node: Node, path: str, parameter: str, scenario: Scenario) -> str | None:
    """SI unit of a sweepable scenario path; ``None`` for an integer (seed)."""
    head, _, rest = parameter.partition(".")
    if head == "initial_state" and rest in STATE_UNITS:
        return STATE_UNITS[rest]
    if head == "push" and rest in ("time", "force", "duration"):
        if scenario.push is None:
            raise node.error(path, f"'{parameter}' needs a 'push' block in the scenario")
        return {"time": "s", "force": "N", "duration": "s"}[rest]
    if head == "setpoint":
        spec = SETPOINT_KINDS.get(scenario.setpoint.kind, {})
        if rest in spec:
            return spec[rest][0]
        raise node.error(path, f"setpoint kind '{scenario.setpoint.kind}' has no '{rest}' "
                         f"(one of {', '.join(spec) or 'none'})")
    if head == "seed" and not rest:
        return None
    if head == "parameters" and "." in rest:
        return ""   # unit checked by the master against the FMU
    if head in ("duration", "step") and not rest:
        return "s"
    raise node.error(path, f"cannot sweep '{parameter}': use initial_state.<x_t|theta|x_t_dot|"
                     "theta_dot>, push.<time|force|duration>, setpoint.<parameter>, seed or "
                     "parameters.<component.variable>")


def parse_sweep(node: Node, block: dict, scenario: Scenario) -> list[Axis]:
    """The axes of a ``sweep:`` block, every point checked (:func:`_check_points`)."""
    axes = []
    for key, spec in block.items():
        path = f"sweep.{key}"
        unit = parameter_unit(node, path, key, scenario)
        if unit is None:  # seed: integers
            vals = _int_range(node, path, spec) if isinstance(spec, dict) else spec
            if not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in vals):
                raise node.error(path, "seeds are non-negative integers")
            axes.append(Axis(key, list(vals), [float(v) for v in vals], ""))
            continue
        if isinstance(spec, list):
            texts, values = [], []
            for j, raw in enumerate(spec):
                q = Quantity(raw, f"{path}.{j}", node)
                if unit == "":
                    # an FMU parameter: its unit is checked by the master (a bare number
                    # for a dimensionless one)
                    q.check_value()
                    values.append(float(ureg.Quantity(raw).to_base_units().magnitude)
                                  if isinstance(raw, str) else float(raw))
                else:
                    values.append(q.to(unit))
                texts.append(raw)
            shown = display_unit(spec[0])
        else:
            qs = {k: Quantity(spec[k], f"{path}.{k}", node) for k in ("from", "to", "step")}
            shown = qs["from"].unit
            target = unit or base_text(spec["from"])
            a, b, h = (qs[k].to(target) for k in ("from", "to", "step"))
            if h <= 0:
                raise node.error(f"{path}.step", "step must be positive")
            if b < a:
                raise node.error(f"{path}.to", "'to' is below 'from'")
            n = int(math.floor((b - a) / h + 1e-9))
            if n > 1000:
                raise node.error(f"{path}.step", f"{n + 1} points: too many (at most 1001)")
            scale = convert(1.0, shown, target)
            values = [a + k * h for k in range(n + 1)]
            if all(isinstance(spec[k], (int, float)) for k in ("from", "to", "step")):
                texts = [float(f"{v:.12g}") for v in values]   # dimensionless: bare numbers
            else:
                texts = [f"{v / scale:.12g} {shown}" for v in values]
        axes.append(Axis(key, texts, values, shown))
    _check_points(node, axes)
    return axes


def _int_range(node: Node, path: str, spec: dict) -> list[int]:
    """Integers of a ``{from, to, step}`` seed range, each key checked with its line."""
    vals = {}
    for k in ("from", "to", "step"):
        v = spec.get(k)
        if isinstance(v, str):
            try:
                v = int(v.strip())
            except ValueError:
                pass
        if isinstance(v, bool) or not isinstance(v, int):
            raise node.error(f"{path}.{k}", f"'{k}' of a seed range is an integer, got "
                             f"{_short(spec.get(k))}")
        vals[k] = v
    if vals["step"] <= 0:
        raise node.error(f"{path}.step", "step must be positive")
    if vals["to"] < vals["from"]:
        raise node.error(f"{path}.to", "'to' is below 'from'")
    n = (vals["to"] - vals["from"]) // vals["step"] + 1
    if n > 1001:
        raise node.error(f"{path}.step", f"{n} points: too many (at most 1001)")
    return list(range(vals["from"], vals["to"] + 1, vals["step"]))


def _short(value) -> str:
    import reprlib
    return reprlib.repr(value)


def _check_points(node: Node, axes: list[Axis]):
    """Every sweep point parses before any run starts: each value of each axis (the others
    at their first value, so the message names the axis and the point), then every
    combination (values that are valid alone can clash, e.g. push time and duration)."""
    first = {a.path: a.texts[0] for a in axes}
    for a in axes:
        for j, text in enumerate(a.texts):
            try:
                scenario_with(node, {**first, a.path: text})
            except InputError as exc:
                where = f"sweep.{a.path}.{j}" if f"sweep.{a.path}.{j}" in node.lines \
                    else f"sweep.{a.path}"
                raise node.error(where, f"sweep point {a.path} = {text}: "
                                 f"{exc.message}") from None
    if len(axes) > 1:
        for point in sweep_points(axes):
            try:
                scenario_with(node, point)
            except InputError as exc:
                shown = ", ".join(f"{k} = {v}" for k, v in point.items())
                raise node.error("sweep", f"sweep point {shown}: {exc.message}") from None


def sweep_points(axes: list[Axis]) -> list[dict[str, Any]]:
    """Cartesian grid of the axes: list of ``{path: quantity text}``."""
    return [dict(zip((a.path for a in axes), combo))
            for combo in itertools.product(*(a.texts for a in axes))]


def parse_search(node: Node, block: dict, scenario: Scenario, ids: list[str]) -> Search:
    """The ``search:`` block: the parameter, its bracket in SI, the requirements it runs."""
    param = block["parameter"]
    unit = parameter_unit(node, "search.parameter", param, scenario)
    if unit is None:
        raise node.error("search.parameter", "cannot search over the seed")
    qs = {k: Quantity(block[k], f"search.{k}", node) for k in ("from", "to", "resolution",
                                                               "minimum")}
    target = unit or base_text(block["minimum"])
    low, high, res, minimum = (qs[k].to(target) for k in ("from", "to", "resolution", "minimum"))
    if high <= low:
        raise node.error("search.to", "'to' must be above 'from'")
    if res <= 0:
        raise node.error("search.resolution", "resolution must be positive")
    if res > high - low:
        raise node.error("search.resolution", "resolution is wider than the search range")
    if not low <= minimum <= high:
        raise node.error("search.minimum", f"minimum {block['minimum']} is outside the search "
                         f"range [{block['from']}, {block['to']}]")
    subset = requirement_subset(node, "search", block, ids)
    shown = qs["minimum"].unit
    # every trial value must parse in the scenario
    scenario_with(node, {param: block["to"]})
    return Search(parameter=param, low=low, high=high, resolution=res, minimum=minimum,
                  unit=shown, unit_text=shown, requirements=subset,
                  text=block.get("text", ""), source=block.get("source", ""),
                  line=node.line("search"))


def scenario_with(node: Node, values: dict[str, Any], text: str | None = None) -> Scenario:
    """Re-parse the scenario block of ``node`` with dotted-path replacements, so a swept
    value goes through the same unit and range checks as a value written in the file."""
    doc = copy.deepcopy(node.value)
    block = doc.setdefault("scenario", {})
    for path, value in values.items():
        head, _, rest = path.partition(".")
        if head == "parameters":
            block.setdefault("parameters", {})[rest] = value
        elif rest:
            sub = block.setdefault(head, {})
            if head == "setpoint" and not isinstance(sub, dict):
                raise node.error("scenario.setpoint", "a constant setpoint written as a bare "
                                 "quantity cannot be swept: write {kind: constant, value: ...}")
            sub[rest] = value
        else:
            block[head] = value
    scenario = parse_scenario(Node(doc, node.file, node.lines), "scenario")
    if values and text is not None:
        # the run's own scenario goes into its log, not the file's nominal one
        import yaml
        changes = ", ".join(f"{k} = {v}" for k, v in values.items())
        text = (f"# {node.file} with {changes}\n"
                + yaml.safe_dump(doc, sort_keys=False, allow_unicode=True))
    return replace(scenario, text=text)


def requirement_subset(node, key: str, block: dict, ids) -> list | None:
    """The ``requirements:`` list of a ``search:`` or ``falsify:`` block (None: all of the
    file's), each id checked against the file's ``ids`` with a located error."""
    subset = block.get("requirements")
    for j, rid in enumerate(subset or ()):
        if rid not in ids:
            from ..names import did_you_mean
            raise node.error(f"{key}.requirements.{j}", f"unknown requirement id "
                             f"'{rid}'{did_you_mean(rid, ids)}")
    return subset
