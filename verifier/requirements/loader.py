"""Load a requirement file: schema, units, scenario, sweep and search, with file:line errors.

Loading has two stages because a quantity's target unit is the unit of the signal it
bounds, which only the FMUs (or the log) know:

1. :func:`load_requirement_file` checks the structure against the JSON Schema, parses the
   scenario block with :func:`verifier.scenario.parse_scenario`, converts every time
   (lag, within, hold, windows) to seconds and checks it against the run, and checks that
   every other quantity is a quantity;
2. :meth:`RequirementFile.bind` looks every signal up in a :class:`SignalCatalog`
   (did-you-mean on a miss) and converts bounds and tolerances to the signal's unit; a
   quantity of the wrong dimension (``10 cm`` against ``plant.theta``) is an error there.

The format is described by ``schema.json`` (generated from the operator registry,
:mod:`verifier.requirements.operators`, whose docstring has an example file);
``requirements/*.yaml`` are complete files.
"""

from __future__ import annotations

import copy
import itertools
import math
import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import pint

from ..errors import InputError
from ..scenario import SETPOINT_KINDS, STATE_UNITS, Scenario, parse_scenario
from ..units import UnitParseError, parse_quantity, ureg
from ..yamlfile import Node, load_yaml_text, read_text_file
from .operators import CHECKS, operator
from .schema import precheck_requirements, validate
from .signals import SignalCatalog, SignalInfo, fmi_unit_to_pint

#: ``system:`` names of the project's own closed loops besides the default (PlantHiFi)
NAMED_SYSTEMS = ("hifi",)

#: the window keys every check body may have (times, seconds)
_WINDOW_KEYS = ("from", "until")


@dataclass
class Quantity:
    """A quantity as written (``"10 cm"``) and where: converted on demand."""

    text: Any
    path: str
    node: Node = field(repr=False, compare=False)

    def to(self, unit: str, what: str = "") -> float:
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
    q = ureg.Quantity(str(text).strip())
    unit = f"{q.units:~}"
    return unit.replace(" / ", "/").replace(" * ", "*").replace(" ** ", "^") or "1"


@dataclass
class Requirement:
    """One requirement of a file. ``params`` are SI after :meth:`RequirementFile.bind`."""

    id: str
    text: str
    source: str
    check: str
    signal: str
    reference: str | None
    raw: dict[str, Any]
    file: str
    line: int | None
    path: str
    params: dict[str, Any] = field(default_factory=dict)
    unit: str = ""               #: display unit of margins (the requirement's own unit)
    signal_unit: str = ""        #: SI unit of the signal (pint text)
    signal_info: SignalInfo | None = None
    #: ``expect: fail`` with this reason (:mod:`verifier.requirements.expect`), else None
    expect_fail: str | None = None
    #: extra signals plotted with the requirement in the report (``show:``)
    show: list[str] = field(default_factory=list)

    def margin_in_unit(self, margin_si: float | None) -> float | None:
        """A margin in the signal's SI unit expressed in the requirement's unit."""
        if margin_si is None or not self.unit or self.unit == "1":
            return margin_si
        scale = ureg.Quantity(1.0, self.unit).to(self.signal_unit or "dimensionless").magnitude
        return margin_si / scale

    def value_in_unit(self, value_si: float) -> float:
        """A value of the signal (SI) in the requirement's unit (for plots)."""
        return self.margin_in_unit(value_si)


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


@dataclass
class CsvLayout:
    """How to read a CSV log: time column and signal columns with units."""

    time_column: str
    time_unit: str
    columns: dict[str, tuple[str, str]]   #: signal -> (column, pint unit)
    delimiter: str = ","


@dataclass
class RequirementFile:
    path: str
    id: str
    title: str
    source: str
    description: str
    scenario: Scenario
    requirements: list[Requirement]
    sweep: list[Axis]
    search: Search | None
    csv: CsvLayout | None
    vehicle: Any                 #: None, a vehicle file path, or an override mapping
    design: dict | None          #: design input overrides (raw, with units)
    system: str | None           #: None = default closed loop, "hifi", else .ssp path
    text: str
    node: Node = field(repr=False)
    bound: bool = False
    #: ``expect: fail`` of the whole file with this reason, else None
    expect_fail: str | None = None
    #: the ``falsify:`` block (:class:`verifier.search.falsify.FalsifySpec`) or None
    falsify: Any = None
    campaign: Any = None         #: :class:`verifier.requirements.campaign.Campaign` or None

    @property
    def stem(self) -> str:
        return Path(self.path).stem

    def signals(self) -> list[str]:
        out = []
        for r in self.requirements:
            for name in (r.signal, r.reference):
                if name and name not in out:
                    out.append(name)
        return out

    def bind(self, catalog: SignalCatalog, parameters: SignalCatalog | None = None
             ) -> "RequirementFile":
        """Resolve signals and convert values to each signal's unit (in place).

        ``parameters``: where the names of ``scenario.parameters`` are looked up (default
        ``catalog``). A log's catalogue holds only its logged signals, not the parameters
        the run set, so a log is bound with the parameters it records (and those of the
        FMUs) here."""
        params = catalog if parameters is None else parameters
        for name in self.scenario.parameters:
            path = f"scenario.parameters.{name}"
            info = params.lookup(name, lambda msg: self.node.error(path, msg.replace(
                "unknown signal", "unknown parameter")))
            if info.causality not in ("parameter", "input"):
                raise self.node.error(path, f"'{name}' is an {info.causality}, not a parameter")
        for req in self.requirements:
            _bind(self.node, req, catalog, self.scenario)
        self.bound = True
        return self

    def scenario_with(self, values: dict[str, Any]) -> Scenario:
        """The file's scenario with dotted ``path -> quantity text`` replacements."""
        return scenario_with(self.node, values, self.text)


# --------------------------------------------------------------------------------------


def load_requirement_file(path: str | Path) -> RequirementFile:
    """Load and check a requirement file (stage 1). Raises InputError with file:line."""
    path = Path(path)
    text = read_text_file(path)
    return requirement_file_from_text(text, str(path))


def requirement_file_from_text(text: str, file: str = "<requirements>") -> RequirementFile:
    node = load_yaml_text(text, file)
    precheck_requirements(node)
    # the scenario parser's messages (with did-you-mean) are more precise than the schema's
    if isinstance(node.value, dict) and "scenario" in node.value:
        scenario = replace(parse_scenario(node, "scenario"), text=text)
    has_campaign = isinstance(node.value, dict) and "campaign" in node.value
    if has_campaign:   # scipy.stats is imported only for a file that has a campaign
        from .campaign import precheck_campaign
        precheck_campaign(node)
    validate(node)
    doc = node.value
    reqs = [_requirement(node, i, item, scenario) for i, item in enumerate(doc["requirements"])]
    if "baseline" in doc:
        reqs += _baseline(node, doc["baseline"], file, doc)
    sweep = _sweep(node, doc.get("sweep"), scenario) if "sweep" in doc else []
    ids = [r.id for r in reqs]
    search = _search(node, doc["search"], scenario, ids) if "search" in doc else None
    csv = _csv(node, doc["csv"]) if "csv" in doc else None
    falsify = None
    if "falsify" in doc:
        from ..search.falsify import parse_falsify
        falsify = parse_falsify(node, doc["falsify"], scenario, ids)
    system = doc.get("system")
    if system in (None, "default"):
        system = None
    elif system in NAMED_SYSTEMS:
        pass    # a closed loop of the project's, built by verify build or into the cache
    else:
        p = (Path(file).parent / system)
        if not p.exists():
            raise node.error("system", f"system file not found: {p}")
        system = str(p)
    vehicle = doc.get("vehicle")
    if isinstance(vehicle, str):
        p = Path(file).parent / vehicle
        if not p.exists():
            raise node.error("vehicle", f"vehicle file not found: {p}")
        vehicle = str(p)
    if vehicle is not None:
        _check_vehicle(node, vehicle)
    design = doc.get("design")
    if design is not None:
        from ..design.inputs import design_inputs_from_mapping
        design_inputs_from_mapping(design, node=node, path="design")
    campaign = None
    if has_campaign:
        from .campaign import parse_campaign
        campaign = parse_campaign(node, scenario, vehicle, design, system)
    return RequirementFile(path=file, id=doc["id"], title=doc["title"],
                           source=doc.get("source", ""), description=doc.get("description", ""),
                           scenario=scenario, requirements=reqs, sweep=sweep, search=search,
                           csv=csv, vehicle=vehicle, design=design, system=system, text=text,
                           node=node, expect_fail=_expectation(node, "", doc),
                           falsify=falsify, campaign=campaign)


def _expectation(node: Node, path: str, item: dict) -> str | None:
    """The reason of an ``expect: fail`` (None without one); a reason needs the mark and
    the mark a reason, so that no expected failure is undocumented."""
    at = (lambda key: f"{path}.{key}" if path else key)  # noqa: E731
    if "expect" in item and "reason" not in item:
        raise node.error(at("expect"), "'expect: fail' needs a 'reason:' saying why it is "
                         "expected to fail")
    if "reason" in item and "expect" not in item:
        raise node.error(at("reason"), "'reason' is given without 'expect: fail'")
    return str(item["reason"]).strip() if "expect" in item else None


def _check_vehicle(node: Node, vehicle):
    vehicle_from_overrides(vehicle, node)


def vehicle_from_overrides(vehicle, node: Node | None = None):
    """A :class:`verifier.vehicle.Vehicle` from a path or an override mapping of the nominal
    vehicle file (sections as in ``verifier/data/vehicle.yaml``)."""
    from importlib import resources

    from ..vehicle import DEFAULT_VEHICLE, load_vehicle, vehicle_from_node
    if vehicle is None:
        return load_vehicle()
    if isinstance(vehicle, str):
        return load_vehicle(vehicle)
    base_text = resources.files("verifier").joinpath("data", DEFAULT_VEHICLE).read_text("utf-8")
    base = load_yaml_text(base_text, f"<builtin {DEFAULT_VEHICLE}>")
    merged = copy.deepcopy(base.value)
    lines = {}
    for section, entries in vehicle.items():
        if not isinstance(entries, dict) or section not in merged:
            merged[section] = entries
        else:
            merged[section].update(entries)
    if node is not None:
        lines = {k[len("vehicle."):]: v for k, v in node.lines.items() if k.startswith("vehicle.")}
        lines[""] = node.line("vehicle")
    try:
        return vehicle_from_node(Node(merged, node.file if node else "<vehicle>", lines))
    except InputError as exc:
        if node is not None:
            exc.field = f"vehicle.{exc.field}" if exc.field else "vehicle"
        raise


def _time(node: Node, path: str, raw) -> float:
    return Quantity(raw, path, node).to("s", "a time")


def _requirement(node: Node, i: int, item: dict, scenario: Scenario) -> Requirement:
    path = f"requirements.{i}"
    check = next(k for k in item if k in CHECKS)
    op = operator(check)
    body = item[check]
    cpath = f"{path}.{check}"
    params: dict[str, Any] = {}
    for key in (*op.time_keys, *_WINDOW_KEYS):
        if key in body:
            params[key] = _time(node, f"{cpath}.{key}", body[key])
    for key in op.value_keys:
        if key in body:
            Quantity(body[key], f"{cpath}.{key}", node).check_value()
    # times against the run
    t0, t1 = scenario.start, scenario.stop
    start = params.get("from", t0)
    stop = params.get("until", t1)
    if "from" in params and not t0 - 1e-9 <= start <= t1 + 1e-9:
        raise node.error(f"{cpath}.from", f"window start {start:g} s is outside the run "
                         f"[{t0:g} s, {t1:g} s]")
    if "until" in params and not t0 - 1e-9 <= stop <= t1 + 1e-9:
        raise node.error(f"{cpath}.until", f"window end {stop:g} s is outside the run "
                         f"[{t0:g} s, {t1:g} s]")
    if stop <= start:
        raise node.error(f"{cpath}.until", f"window end {stop:g} s is not after its start "
                         f"{start:g} s")
    for key in op.time_keys:
        if key in params:
            if params[key] < 0:
                raise node.error(f"{cpath}.{key}", f"{key} must not be negative, got "
                                 f"{body[key]!r}")
            if params[key] > stop - start + 1e-9:
                raise node.error(f"{cpath}.{key}", f"{key} {body[key]} is longer than the "
                                 f"window of the run ({stop - start:g} s)")
    op.validate(node, cpath, body, params, start, stop)
    if body.get("abs") and ("target" in body or "band" in body):
        raise node.error(f"{cpath}.abs", "'abs' applies to 'below'/'above' bounds, not to a "
                         "target band")
    if ("target" in body) != ("band" in body):
        raise node.error(cpath, "a band needs both 'target' and 'band'")
    if ("target" in body) and ("below" in body or "above" in body):
        raise node.error(cpath, "give either a target band or below/above bounds, not both")
    return Requirement(id=item["id"], text=item["text"], source=item.get("source", ""),
                       check=check, signal=body["signal"], reference=body.get("reference"),
                       raw=dict(body), file=node.file, line=node.line(path), path=cpath,
                       params=params, expect_fail=_expectation(node, path, item),
                       show=list(item.get("show") or []))


def _baseline(node: Node, block: dict, file: str, doc: dict) -> list[Requirement]:
    """One requirement ``baseline-<signal>`` per compared signal (:mod:`verifier.compare`)."""
    for other in ("sweep", "search"):
        if other in doc:
            raise node.error("baseline", f"a baseline compares the nominal run; a file with "
                             f"a '{other}' cannot have one (put it in its own file)")
    log = Path(file).parent / block["log"]
    if not log.is_file():
        raise node.error("baseline.log", f"baseline log not found: {log}")
    from ..log import read_log
    base = read_log(log)
    names = block.get("signals") or sorted(n for n, sg in base.signals.items()
                                           if sg.type == "Real")
    for j, name in enumerate(names):
        if name not in base.signals:
            from ..names import did_you_mean
            raise node.error(f"baseline.signals.{j}", f"the baseline log has no signal "
                             f"'{name}'{did_you_mean(name, base.signals)}")
    params: dict[str, Any] = {"rel_tol": float(block.get("rel_tol", 0.0)), "log": str(log)}
    params["time_tol"] = _time(node, "baseline.time_tol", block["time_tol"]) \
        if "time_tol" in block else 0.0
    tol = block.get("abs_tol")
    out = []
    for name in names:
        raw: dict[str, Any] = {"signal": name}
        if isinstance(tol, dict):
            if name in tol:
                raw["abs_tol"] = tol[name]
        elif tol is not None and _same_dim(_base_text(tol) if _has_unit(tol) else "",
                                           fmi_unit_to_pint(base.signals[name].unit)):
            raw["abs_tol"] = tol
        for key in ("abs_tol",):
            if key in raw:
                Quantity(raw[key], f"baseline.{key}", node).check_quantity()
        text = (f"{name} matches the baseline {block['log']} within "
                + (f"{raw['abs_tol']}" if "abs_tol" in raw else "0")
                + (f" or {params['rel_tol']:g} of |baseline|" if params["rel_tol"] else "")
                + (f", ±{block['time_tol']} in time" if "time_tol" in block else ""))
        out.append(Requirement(id=f"baseline-{name}", text=text,
                               source=block.get("source", doc.get("source", "")),
                               check="baseline", signal=name, reference=None, raw=raw,
                               file=node.file, line=node.line("baseline"), path="baseline",
                               params=dict(params)))
    return out


def _has_unit(text) -> bool:
    try:
        q = ureg.Quantity(str(text).strip())
    except Exception:
        return False
    return isinstance(q, pint.Quantity) and not q.unitless


def _bind(node: Node, req: Requirement, catalog: SignalCatalog, scenario: Scenario):
    err = lambda sub: (lambda msg: node.error(f"{req.path}.{sub}", msg))  # noqa: E731
    info = catalog.lookup(req.signal, err("signal"))
    shown = req.path.rpartition(".")[0]   # requirements.<i>
    for j, name in enumerate(req.show):
        catalog.lookup(name, lambda msg, j=j: node.error(f"{shown}.show.{j}", msg))
    op = operator(req.check)
    op.check_signal(node, req, info)
    unit = info.unit
    req.signal_info = info
    req.signal_unit = unit
    if req.reference is not None:
        rinfo = catalog.lookup(req.reference, err("reference"))
        if not _same_dim(rinfo.unit, unit):
            raise node.error(f"{req.path}.reference", f"reference '{req.reference}' is in "
                             f"{rinfo.unit or '1'}, signal '{req.signal}' in {unit or '1'}: "
                             "different dimensions")
        req.params["reference_unit"] = rinfo.unit
    what = f"{req.signal} [{unit or '1'}]"
    for key in op.value_keys:
        if key in req.raw:
            req.params[key] = Quantity(req.raw[key], f"{req.path}.{key}", node).to(unit or "", what)
    for key in ("tolerance", "band"):
        if key in req.params and req.params[key] < 0:
            raise node.error(f"{req.path}.{key}", f"{key} must not be negative, got "
                             f"{req.raw[key]!r}")
    if req.raw.get("abs") and "below" in req.params and req.params["below"] < 0:
        raise node.error(f"{req.path}.below", "a bound on |signal| below a negative value "
                         "can never hold")
    if "below" in req.params and "above" in req.params and op.two_sided and \
            req.params["above"] > req.params["below"]:
        raise node.error(f"{req.path}.above", f"empty region: above {req.raw['above']} is "
                         f"greater than below {req.raw['below']}")
    req.params["abs"] = bool(req.raw.get("abs", False))
    req.unit = next((Quantity(req.raw[k], "", node).unit for k in op.display_keys
                     if k in req.raw), "")
    if not req.unit and not op.boolean:
        req.unit = unit


def _same_dim(a: str, b: str) -> bool:
    return ureg.parse_units(a or "").dimensionality == ureg.parse_units(b or "").dimensionality


# --------------------------------------------------------------------------------------
# sweep and search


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


def _sweep(node: Node, block: dict, scenario: Scenario) -> list[Axis]:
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
            target = unit or _base_text(spec["from"])
            a, b, h = (qs[k].to(target) for k in ("from", "to", "step"))
            if h <= 0:
                raise node.error(f"{path}.step", "step must be positive")
            if b < a:
                raise node.error(f"{path}.to", "'to' is below 'from'")
            n = int(math.floor((b - a) / h + 1e-9))
            if n > 1000:
                raise node.error(f"{path}.step", f"{n + 1} points: too many (at most 1001)")
            scale = ureg.Quantity(1.0, shown).to(target).magnitude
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


def _base_text(raw) -> str:
    return str(ureg.Quantity(str(raw)).to_base_units().units)


def sweep_points(axes: list[Axis]) -> list[dict[str, Any]]:
    """Cartesian grid of the axes: list of ``{path: quantity text}``."""
    return [dict(zip((a.path for a in axes), combo))
            for combo in itertools.product(*(a.texts for a in axes))]


def _search(node: Node, block: dict, scenario: Scenario, ids: list[str]) -> Search:
    param = block["parameter"]
    unit = parameter_unit(node, "search.parameter", param, scenario)
    if unit is None:
        raise node.error("search.parameter", "cannot search over the seed")
    qs = {k: Quantity(block[k], f"search.{k}", node) for k in ("from", "to", "resolution",
                                                               "minimum")}
    target = unit or _base_text(block["minimum"])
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
    subset = block.get("requirements")
    if subset is not None:
        for j, rid in enumerate(subset):
            if rid not in ids:
                from ..scenario import did_you_mean
                raise node.error(f"search.requirements.{j}", f"unknown requirement id "
                                 f"'{rid}'{did_you_mean(rid, ids)}")
    shown = qs["minimum"].unit
    # every trial value must parse in the scenario
    scenario_with(node, {param: block["to"]})
    return Search(parameter=param, low=low, high=high, resolution=res, minimum=minimum,
                  unit=shown, unit_text=shown, requirements=subset,
                  text=block.get("text", ""), source=block.get("source", ""),
                  line=node.line("search"))


def _csv(node: Node, block: dict) -> CsvLayout:
    def column(path, name, spec):
        col, unit = (name, spec) if isinstance(spec, str) else (spec.get("column", name),
                                                                 spec["unit"])
        try:
            unit = fmi_unit_to_pint(unit) if unit not in ("1", "") else ""
            ureg.parse_units(unit)
        except Exception:
            raise node.error(path, f"unknown unit '{unit}'") from None
        return col, unit
    tcol, tunit = column("csv.time", "time", block["time"])
    if ureg.parse_units(tunit).dimensionality != ureg.parse_units("s").dimensionality:
        raise node.error("csv.time", f"the time column's unit must be a time, got '{tunit}'")
    cols = {}
    for name, spec in block["signals"].items():
        if name.count(".") != 1:
            raise node.error(f"csv.signals.{name}", f"'{name}' is not a signal name "
                             "'component.variable'")
        cols[name] = column(f"csv.signals.{name}", name, spec)
    return CsvLayout(tcol, tunit, cols, block.get("delimiter", ","))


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
