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
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..units import ureg
from ..yamlfile import Node
from .distributions import SAMPLERS, Distribution, parse_distribution, unit_samples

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


# running and summarising: .campaign_run (imported on use: it needs this module)
def __getattr__(name):
    if name in ("RequirementStats", "CampaignOutcome", "run_campaign", "summarise", "numeric"):
        from . import campaign_run
        return getattr(campaign_run, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
