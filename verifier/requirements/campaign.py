"""Robustness campaigns: Monte Carlo over parameter uncertainty and noise, with a
statistical verdict.

A requirement file's ``campaign`` block::

    campaign:
      samples: 200
      sampler: sobol            # random | latin-hypercube | sobol (scipy.stats.qmc)
      seed: 7
      vary:
        vehicle.chassis.mass: {normal: {std: 5 %}}      # mean: the nominal value
        parameters.sensors.gyro_bias: {normal: {mean: 0 deg/s, std: 0.5 deg/s}}
        push.time: {uniform: {low: 2 s, high: 20 s}}
      pass_probability: 0.95    # required, at the confidence below
      confidence: 0.95

Varied paths: those a ``sweep`` takes (``parameters.<component.variable>``, scenario fields
``initial_state.*``, ``push.*``, ``setpoint.*``, ``seed``), vehicle-file values
``vehicle.<section>.<key>`` (the plant and sensors change, the controller keeps the gains
designed on the nominal vehicle: that is what robustness means) and design inputs
``design.<key>`` / ``design.x_max.<i>`` (the gains are re-derived, as a ``design:`` block
does). Distributions: :mod:`.distributions`. Sample ``i`` is a pure function of the file,
the campaign seed and ``i``: its values come from row ``i`` of the sampler's design and,
unless ``seed`` is varied, its noise seed from ``SeedSequence([seed, i])``; so results are
identical for any number of workers and any completion order.

Verdict (:mod:`.statistics`): the file passes when the lower end of the two-sided
Clopper-Pearson interval of the probability that a sample passes every requirement, at
``confidence``, is at least ``pass_probability``. The same statistics are given per
requirement, with margin percentiles, the worst samples and a sensitivity ranking.
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..units import ureg
from ..yamlfile import Node
from .operators import operator
from .distributions import SAMPLERS, Distribution, parse_distribution, unit_samples
from .statistics import clopper_pearson, margin_percentiles, rank_correlations

#: keys of a campaign block
KEYS = ("samples", "sampler", "seed", "vary", "pass_probability", "confidence", "text",
        "source")
#: design inputs a campaign can vary -> SI unit (x_max.<i>: the i-th Bryson limit)
DESIGN_UNITS = {"u_max": "N*m", "placement_pole": "1/s", "period": "s",
                "accel_motion_std": "rad", "x_max.0": "m", "x_max.1": "rad",
                "x_max.2": "m/s", "x_max.3": "rad/s"}
#: samples listed as the worst, per requirement and for the file
WORST_LISTED = 5
MAX_SAMPLES = 100_000


@dataclass
class Campaign:
    samples: int
    sampler: str
    seed: int
    vary: list[Distribution]
    pass_probability: float
    confidence: float
    text: str = ""
    source: str = ""
    line: int | None = None

    def sample_values(self, n: int | None = None) -> list[dict[str, Any]]:
        """``{path: value text}`` of samples 0..n-1 (default: ``samples``)."""
        n = self.samples if n is None else n
        continuous = [d for d in self.vary]
        u = unit_samples(self.sampler, n, len(continuous), self.seed)
        columns = [d.sample(u[:, j]) for j, d in enumerate(continuous)]
        varied_seed = any(d.path == "seed" for d in self.vary)
        out = []
        for i in range(n):
            values = {d.path: d.text(columns[j][i]) for j, d in enumerate(continuous)}
            if not varied_seed:
                values["seed"] = sample_seed(self.seed, i)
            out.append(values)
        return out


def sample_seed(campaign_seed: int, index: int) -> int:
    """Noise seed of sample ``index``: from the campaign seed and the index only."""
    return int(np.random.SeedSequence([campaign_seed, index]).generate_state(1)[0] % 2 ** 31)


# --------------------------------------------------------------------------------------
# the block


def precheck_campaign(node: Node) -> None:
    """Structure of the ``campaign`` block, with messages a user can act on (run before
    the JSON Schema, whose wording for these is "is not valid under any of the given
    schemas")."""
    doc = node.value
    if not isinstance(doc, dict) or "campaign" not in doc:
        return
    block = doc["campaign"]
    if not isinstance(block, dict):
        raise node.error("campaign", "expected a mapping (samples, sampler, seed, vary, "
                         "pass_probability, confidence)")
    from ..names import did_you_mean
    for key in block:
        if key not in KEYS:
            raise node.error(f"campaign.{key}", f"unknown key '{key}' in 'campaign'"
                             f"{did_you_mean(str(key), list(KEYS))} (keys: {', '.join(KEYS)})")
    for key in ("samples", "vary", "pass_probability"):
        if key not in block:
            raise node.error("campaign", f"missing '{key}'")
    n = block["samples"]
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_SAMPLES:
        raise node.error("campaign.samples", f"expected a whole number of samples from 1 to "
                         f"{MAX_SAMPLES}, got {n!r}")
    sampler = block.get("sampler", "random")
    if sampler not in SAMPLERS:
        raise node.error("campaign.sampler", f"'{sampler}' is not one of {', '.join(SAMPLERS)}"
                         f"{did_you_mean(str(sampler), list(SAMPLERS))}")
    seed = block.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise node.error("campaign.seed", f"expected a non-negative integer, got {seed!r}")
    for key in ("pass_probability", "confidence"):
        if key in block:
            p = block[key]
            if isinstance(p, str) and p.strip().endswith("%"):
                raise node.error(f"campaign.{key}", f"write a probability as a number between "
                                 f"0 and 1 (e.g. 0.99), got {p!r}")
            if isinstance(p, bool) or not isinstance(p, (int, float)) or not 0 < p < 1:
                raise node.error(f"campaign.{key}", f"expected a probability strictly between "
                                 f"0 and 1 (e.g. 0.95), got {p!r}")
    vary = block["vary"]
    if not isinstance(vary, dict) or not vary:
        raise node.error("campaign.vary", "expected a mapping of path: distribution, e.g. "
                         "'vehicle.chassis.mass: {normal: {std: 5 %}}'")
    from .distributions import DISTRIBUTIONS
    names = ", ".join(DISTRIBUTIONS)
    for path, spec in vary.items():
        where = f"campaign.vary.{path}"
        if not isinstance(spec, dict) or len(spec) != 1:
            got = (f"{len(spec)} keys ({', '.join(map(str, spec))})" if isinstance(spec, dict)
                   else repr(spec))
            raise node.error(where, f"expected one distribution, e.g. '{{normal: {{std: 5 %}}}}'"
                             f" (one of {names}), got {got}")
        kind = next(iter(spec))
        if kind not in DISTRIBUTIONS:
            raise node.error(f"{where}.{kind}", f"unknown distribution '{kind}' (one of "
                             f"{names}){did_you_mean(str(kind), list(DISTRIBUTIONS))}")
        # the parameters' own checks (keys, units, ranges) are parse_distribution's


def parse_campaign(node: Node, scenario, vehicle, design, system) -> Campaign:
    """The checked campaign block of a requirement file (stage 1 of loading)."""
    block = node.value["campaign"]
    dists = []
    for path, spec in block["vary"].items():
        where = f"campaign.vary.{path}"
        unit, nominal = path_unit(node, where, str(path), scenario, vehicle, design, system,
                                  spec)
        dists.append(parse_distribution(node, where, spec, unit, nominal, name=str(path)))
    camp = Campaign(samples=block["samples"], sampler=block.get("sampler", "random"),
                    seed=block.get("seed", 0), vary=dists,
                    pass_probability=float(block["pass_probability"]),
                    confidence=float(block.get("confidence", 0.95)),
                    text=block.get("text", ""), source=block.get("source", ""),
                    line=node.line("campaign"))
    # the extremes of every continuous distribution must be accepted by the scenario
    from .loader import scenario_with
    probe = {d.path: d.text(d.sample(np.array([0.5]))[0]) for d in dists
             if not d.path.startswith(("vehicle.", "design."))}
    try:
        scenario_with(node, probe)
    except Exception as exc:
        from ..errors import InputError
        if isinstance(exc, InputError):
            exc.field = exc.field or "campaign.vary"
        raise
    return camp


def path_unit(node: Node, where: str, path: str, scenario, vehicle, design, system,
              spec=None) -> tuple[str | None, float | None]:
    """(unit of the samples, nominal value in it) of a varied path; unit None = integer."""
    head, _, rest = path.partition(".")
    if head == "vehicle":
        return _vehicle_unit(node, where, rest, vehicle)
    if head == "design":
        if rest not in DESIGN_UNITS:
            raise node.error(where, f"cannot vary design input '{rest}' (one of "
                             f"{', '.join(DESIGN_UNITS)})")
        from ..design.inputs import DesignInputs, design_inputs_from_mapping
        base = design_inputs_from_mapping(design, node=node, path="design") if design else \
            DesignInputs()
        key, _, idx = rest.partition(".")
        value = getattr(base, key)
        nominal = float(value[int(idx)] if idx else value)
        return DESIGN_UNITS[rest], nominal
    from .loader import parameter_unit
    unit = parameter_unit(node, where, path, scenario)
    if unit is None:
        return None, float(scenario.seed)
    if head == "parameters":
        return _parameter_unit(node, where, rest, scenario, system, spec)
    nominal = None
    if head == "initial_state":
        nominal = float(scenario.initial_state.get(rest, 0.0))
    elif head == "push":
        nominal = float(getattr(scenario.push, rest))
    elif head == "setpoint":
        nominal = scenario.setpoint.params.get(rest)
    elif head in ("duration", "step"):
        nominal = float(getattr(scenario, head))
    return unit, nominal


def _vehicle_unit(node, where, rest, vehicle):
    from importlib import resources

    from ..vehicle import DEFAULT_VEHICLE
    from ..yamlfile import load_yaml, load_yaml_text
    section, _, key = rest.partition(".")
    if isinstance(vehicle, str):
        base = load_yaml(vehicle).value
    else:
        text = resources.files("verifier").joinpath("data", DEFAULT_VEHICLE).read_text("utf-8")
        base = copy.deepcopy(load_yaml_text(text, DEFAULT_VEHICLE).value)
        for sec, entries in (vehicle or {}).items():
            if isinstance(entries, dict) and isinstance(base.get(sec), dict):
                base[sec].update(entries)
    from ..names import did_you_mean
    if section not in base or not isinstance(base[section], dict):
        raise node.error(where, f"unknown vehicle section '{section}'"
                         f"{did_you_mean(section, list(base))} (vehicle.<section>.<key>, "
                         f"sections: {', '.join(base)})")
    if key not in base[section]:
        raise node.error(where, f"vehicle section '{section}' has no '{key}'"
                         f"{did_you_mean(key, list(base[section]))} (keys: "
                         f"{', '.join(base[section])})")
    raw = base[section][key]
    if isinstance(raw, bool):
        raise node.error(where, f"vehicle.{rest} is not a number")
    if isinstance(raw, int):
        return None, float(raw)
    if isinstance(raw, float):
        return "", raw
    from .loader import display_unit
    unit = display_unit(raw)
    unit = "" if unit == "1" else unit
    return unit, float(ureg.Quantity(str(raw)).to(unit or "dimensionless").magnitude)


def _parameter_unit(node, where, name, scenario, system, spec):
    """FMU unit and start value of ``parameters.<component.variable>`` in the default
    closed loop; a custom system's unit is the one the distribution is written in."""
    from .signals import fmi_unit_to_pint
    if system is None:
        from ..fmubuild.builder import model_spec, resolve_vehicle
        from ..system.closed_loop import COMPONENTS
        comp, _, var = name.partition(".")
        model = COMPONENTS.get(comp)
        if model is not None and model != "Scenario":
            v = resolve_vehicle(None)
            for variable in model_spec(model, v, _nominal_design(v)).variables:
                if variable.name == var and variable.causality == "parameter":
                    if variable.type != "Real":
                        return None, float(variable.start)
                    unit = fmi_unit_to_pint(variable.unit)
                    nominal = scenario.parameters.get(name, variable.start)
                    try:
                        nominal = float(nominal)
                    except (TypeError, ValueError):
                        nominal = float(variable.start)
                    return unit, nominal
        # an unknown name is reported by the master, with did-you-mean, at bind time
    # unit from the first absolute quantity of the distribution
    for raw in _quantities(spec):
        try:
            q = ureg.Quantity(str(raw))
            return str(q.to_base_units().units) if not q.dimensionless else "", None
        except Exception:
            continue
    return "", None


_DESIGN_CACHE: dict = {}


def _nominal_design(vehicle):
    if "nominal" not in _DESIGN_CACHE:
        from ..design import design_controller
        _DESIGN_CACHE["nominal"] = design_controller(vehicle)
    return _DESIGN_CACHE["nominal"]


def _quantities(spec):
    if isinstance(spec, dict):
        for v in spec.values():
            yield from _quantities(v)
    elif isinstance(spec, list):
        for v in spec:
            yield from _quantities(v)
    elif isinstance(spec, str) and not spec.strip().endswith("%"):
        yield spec


# --------------------------------------------------------------------------------------
# running


@dataclass
class RequirementStats:
    id: str
    unit: str
    samples: int
    passed: int
    interval: Any
    percentiles: dict
    sensitivity: list
    worst: list

    def to_dict(self) -> dict:
        return {"id": self.id, "unit": self.unit, "samples": self.samples,
                "passed": self.passed, "pass_probability": self.interval.to_dict(),
                "margin_percentiles": self.percentiles,
                "sensitivity": [{"parameter": p, "rank_correlation": r}
                                for p, r in self.sensitivity],
                "worst": self.worst}


@dataclass
class CampaignOutcome:
    campaign: Campaign
    requested: int
    outcomes: list            #: RunOutcome per sample (None: did not finish)
    values: list[dict]        #: varied values per sample
    complete: bool
    interval: Any = None
    requirements: list[RequirementStats] = field(default_factory=list)
    sensitivity: list = field(default_factory=list)
    worst: list = field(default_factory=list)
    wall_time: float = 0.0

    @property
    def finished(self) -> list[int]:
        return [i for i, o in enumerate(self.outcomes) if o is not None]

    @property
    def passed_count(self) -> int:
        return sum(1 for o in self.outcomes if o is not None and o.passed)

    @property
    def passed(self) -> bool:
        return self.complete and self.interval.low >= self.campaign.pass_probability

    @property
    def verdict(self) -> str:
        if not self.complete:
            return "incomplete"
        return "pass" if self.passed else "fail"

    def to_dict(self) -> dict:
        c = self.campaign
        return {"samples": len(self.finished), "requested": self.requested,
                "passed": self.passed_count,
                "pass_probability": self.interval.to_dict(),
                "required": c.pass_probability, "verdict": self.verdict,
                "complete": self.complete, "sampler": c.sampler, "seed": c.seed,
                "text": c.text, "source": c.source,
                "vary": [{"parameter": d.path, "distribution": d.describe(),
                          "unit": d.unit if d.unit is not None else "",
                          "nominal": d.nominal} for d in c.vary],
                "requirements": [r.to_dict() for r in self.requirements],
                "sensitivity": [{"parameter": p, "rank_correlation": r}
                                for p, r in self.sensitivity],
                "worst": self.worst,
                "runs": [None if o is None else
                         {"index": i, "name": o.name, "values": self.values[i],
                          "passed": o.passed, "status": o.status, "log": o.log,
                          "log_sha256_without_wallclock": o.log_digest,
                          "margins": {r.id: _num(r.margin) for r in o.results},
                          "failed": [r.id for r in o.results if not r.passed]}
                         for i, o in enumerate(self.outcomes)]}


def _num(x):
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def numeric(value) -> float:
    """A sampled value text (``'0.51 kg'``, ``'3'``, 17) as the number the ranking uses."""
    if isinstance(value, (int, float)):
        return float(value)
    return float(str(value).split()[0])


def run_campaign(rf, runs_dir: Path, *, executor, progress: Callable | None = None,
                 ssp: str | None = None, keep_logs: str = "worst",
                 samples: int | None = None) -> CampaignOutcome:
    """Run the campaign of ``rf`` on ``executor``; logs (as ``keep_logs`` keeps them) under
    ``runs_dir``. ``samples`` overrides the file's count."""
    from .runs import LogKeeper, _checked, _worker, trace_signals  # noqa: F401
    c = rf.campaign
    n = samples or c.samples
    values = c.sample_values(n)
    keeper = LogKeeper(keep_logs)
    path = str(Path(rf.path).absolute())
    runs_dir = Path(runs_dir).absolute()
    width = len(str(n - 1))
    tasks = []
    for i, v in enumerate(values):
        name = f"sample-{i:0{width}d}"
        log = str(runs_dir / f"{name}.mcap") if keeper.writes_logs else None
        tasks.append(((path, rf.text), name, v, log, None, False, (), ssp, rf.design))
    say = progress or (lambda msg, **kw: None)
    expect = getattr(progress, "expect", None)
    if expect is not None:
        expect(n)
    t0 = time.monotonic()
    count = [0, 0]

    def tick(i, value):
        out = _checked(value)
        keeper.add(i, out)
        count[0] += 1
        count[1] += 0 if out.passed else 1
        elapsed = time.monotonic() - t0
        eta = elapsed / count[0] * (n - count[0])
        msg = (f"[{count[0]}/{n}] {rf.stem}: campaign, {count[1]} failed, "
               f"ETA {_duration(eta)}")
        try:
            say(msg, last=count[0] == n)
        except TypeError:   # a plain callable
            say(msg)

    mapped = executor.map(_worker, tasks, progress=tick)
    out = CampaignOutcome(campaign=c, requested=n, outcomes=list(mapped.results),
                          values=[{k: str(x) for k, x in v.items()} for v in values],
                          complete=mapped.complete, wall_time=time.monotonic() - t0)
    summarise(out, rf)
    return out


def _duration(s: float) -> str:
    s = int(round(s))
    return f"{s // 60}m{s % 60:02d}s" if s >= 60 else f"{s}s"


def summarise(out: CampaignOutcome, rf) -> None:
    """Pass probability, per-requirement statistics, sensitivity and worst samples of the
    finished samples (in index order, so the same for any completion order)."""
    c = out.campaign
    idx = out.finished
    runs = [out.outcomes[i] for i in idx]
    out.interval = clopper_pearson(sum(r.passed for r in runs), len(runs), c.confidence)
    columns = {d.path: np.array([numeric(out.values[i][d.path]) for i in idx])
               for d in c.vary}
    out.requirements = []
    for req in rf.requirements:
        res = [next((r for r in run.results if r.id == req.id), None) for run in runs]
        margins = [None if r is None else r.margin for r in res]
        ok = sum(1 for r in res if r is not None and r.passed)
        ranked = sorted(range(len(idx)), key=lambda k: (
            -math.inf if margins[k] is None else margins[k], idx[k]))
        boolean = operator(req.check).boolean
        if boolean:   # no margin: the worst are the failures
            ranked = [k for k in ranked if res[k] is None or not res[k].passed]
        worst = [{"index": idx[k], "margin": _num(margins[k]),
                  "passed": bool(res[k] is not None and res[k].passed),
                  "values": out.values[idx[k]], "log": runs[k].log}
                 for k in ranked[:WORST_LISTED]]
        if boolean:   # no margin: rank against passing
            passes = [1.0 if r is not None and r.passed else 0.0 for r in res]
            sens = rank_correlations(columns, passes) if 0 < ok < len(res) else []
        else:
            sens = rank_correlations(columns, margins) if any(
                m is not None for m in margins) or ok < len(res) else []
        out.requirements.append(RequirementStats(
            id=req.id, unit=req.unit, samples=len(res), passed=ok,
            interval=clopper_pearson(ok, len(res), c.confidence),
            percentiles=margin_percentiles(margins) if not boolean else {},
            sensitivity=sens, worst=worst))
    # the file: a sample passes when every requirement does; ranking against pass/fail
    passes = [1.0 if r.passed else 0.0 for r in runs]
    out.sensitivity = rank_correlations(columns, passes) if 0 < sum(passes) < len(passes) \
        else []
    failed = [k for k in range(len(runs)) if not runs[k].passed]
    out.worst = [{"index": idx[k], "failed": [r.id for r in runs[k].results if not r.passed],
                  "values": out.values[idx[k]], "log": runs[k].log}
                 for k in failed[:WORST_LISTED]]
