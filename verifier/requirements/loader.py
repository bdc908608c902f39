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

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ..scenario import Scenario, parse_scenario
from ..units import convert, ureg
from ..yamlfile import Node, load_yaml_text, read_text_file
from .operators import CHECKS, operator
from .overrides import vehicle_from_overrides
from .quantities import Quantity, base_text, display_unit, has_unit, same_dim  # noqa: F401
from .schema import precheck_requirements, validate
from .signals import SignalCatalog, SignalInfo, fmi_unit_to_pint
from .sweep import (Axis, Search, parameter_unit, parse_search, parse_sweep,  # noqa: F401
                    scenario_with, sweep_points)

#: ``system:`` names of the project's own closed loops besides the default (PlantHiFi)
NAMED_SYSTEMS = ("hifi",)

#: the window keys every check body may have (times, seconds)
_WINDOW_KEYS = ("from", "until")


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
        return margin_si / convert(1.0, self.unit, self.signal_unit)

    def value_in_unit(self, value_si: float) -> float:
        """A value of the signal (SI) in the requirement's unit (for plots)."""
        return self.margin_in_unit(value_si)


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
    #: early stop of runs that are only evaluated (:mod:`verifier.requirements.early_stop`;
    #: ``verify --early-stop``), not a key of the file
    early_stop: str = "final"

    @property
    def stem(self) -> str:
        return Path(self.path).stem

    def signals(self) -> list[str]:
        """The signals and references the requirements name, each once, in file order."""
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
    """Load and check the requirement file ``text`` (stage 1); ``file`` names it in errors
    and is where relative paths (system, vehicle, baseline log) are resolved from."""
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
    sweep = parse_sweep(node, doc.get("sweep"), scenario) if "sweep" in doc else []
    ids = [r.id for r in reqs]
    search = parse_search(node, doc["search"], scenario, ids) if "search" in doc else None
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
        vehicle_from_overrides(vehicle, node)   # every override checked at load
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
        elif tol is not None and same_dim(base_text(tol) if has_unit(tol) else "",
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
        if not same_dim(rinfo.unit, unit):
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


