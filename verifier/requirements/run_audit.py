"""The audit of a recorded run: does the log's run manifest (:mod:`verifier.log.manifest`)
describe a run of this requirement file?

A log carries its scenario (the text of the file it was run from), the run settings (step,
scheme, seed) and every FMU parameter value the master set, so it is checked against the
file: the scenario, the run settings, and the parameter values the file implies (its
``vehicle:`` and ``design:`` overrides as the master turns them into FMU parameters,
:func:`verifier.master.run.model_parameters`, and the scenario's own,
:func:`verifier.scenario.scenario_parameters`). Evaluating a log of another run would verify
nothing, hence every difference is reported (and fails the file).

Numbers are compared by one rule, :func:`same`: integers (and Booleans, as 0/1) exactly,
reals within :data:`REL_TOL` relative (:data:`ABS_TOL` absolute, for zeros).
"""

from __future__ import annotations

import math
from typing import Any

from ..errors import InputError
from ..log.manifest import RunManifest
from ..log.writer import META_SIGNALS
from .loader import RequirementFile

#: relative tolerance of :func:`same` on reals. A value reaches the log through ``repr``
#: (exact) but the file's value is rebuilt here: the YAML's decimal quantity converted to
#: SI, a design recomputed (an LQR solve) in another process; these agree to a few units
#: in the last place (~1e-15), while any real change of a setting is many orders larger.
REL_TOL = 1e-9
#: absolute tolerance of :func:`same` [in the value's own unit], so that 0 and -0.0 or a
#: rounding residue of 1e-17 compare equal to zero
ABS_TOL = 1e-15


def same(a, b, fill=None) -> bool:
    """Whether a logged value ``a`` and the file's ``b`` are the same setting: mappings key
    by key (a key missing on one side is ``fill``, or a difference when ``fill`` is None),
    integers and Booleans exactly, other numbers within :data:`REL_TOL`, anything else
    by equality."""
    if isinstance(a, dict) and isinstance(b, dict):
        if fill is None and set(a) != set(b):
            return False
        return all(same(a.get(k, fill), b.get(k, fill)) for k in set(a) | set(b))
    if isinstance(a, int) and isinstance(b, int):   # seeds: exact (bool is an int: 0/1)
        return a == b
    try:
        return math.isclose(float(a), float(b), rel_tol=REL_TOL, abs_tol=ABS_TOL)
    except (TypeError, ValueError):
        return a == b


def compare_metadata(metadata: dict, rf: RequirementFile) -> list[str]:
    """Every difference between the run the log records and the run the file describes:
    scenario, run settings, parameter values (empty if the log is a run of this file)."""
    manifest = RunManifest.from_metadata(metadata)
    issues, differs = compare_scenario(manifest, rf)
    issues += compare_run_settings(manifest, rf, skip=differs)
    issues += compare_parameters(manifest, rf, metadata)
    return issues


def compare_scenario(manifest: RunManifest, rf: RequirementFile) -> tuple[list[str], set[str]]:
    """Differences between the log's scenario text and the file's scenario, and the names
    of the scenario fields that differ."""
    if manifest.scenario_text is None:
        return ["the log records no scenario: it cannot be checked against the file"], set()
    from ..scenario import scenario_from_text
    try:
        logged = scenario_from_text(manifest.scenario_text, "<log scenario>")
    except InputError as exc:
        return [f"the log's scenario cannot be read: {exc}"], set()
    mine = rf.scenario
    issues, differs = [], set()
    for name in ("start", "duration", "step", "scheme", "seed"):
        a, b = getattr(logged, name), getattr(mine, name)
        if not same(a, b):
            issues.append(f"scenario {name}: log {a!r}, file {b!r}")
            differs.add(name)
    if not same(logged.initial_state, mine.initial_state, fill=0.0):
        issues.append(f"scenario initial_state: log {logged.initial_state}, file "
                      f"{mine.initial_state}")
    if logged.setpoint != mine.setpoint:
        issues.append(f"scenario setpoint: log {logged.setpoint.kind} {logged.setpoint.params}, "
                      f"file {mine.setpoint.kind} {mine.setpoint.params}")
    if logged.push != mine.push:
        issues.append(f"scenario push: log {_push_text(logged.push)}, "
                      f"file {_push_text(mine.push)}")
    if not same(logged.parameters, mine.parameters):
        issues.append(f"scenario parameters: log {logged.parameters}, file {mine.parameters}")
    return issues, differs


#: manifest field -> scenario attribute, in the order the differences are listed
_RUN_FIELDS = {"step_s": "step", "start_s": "start", "scheme": "scheme", "seed": "seed"}


def compare_run_settings(manifest: RunManifest, rf: RequirementFile,
                         skip: set[str] = frozenset()) -> list[str]:
    """The step, start, scheme and seed the master actually ran with (the manifest's run
    record; ``verify simulate --step``/``--scheme`` override the scenario text) against the
    file. Fields in ``skip`` were already reported as scenario differences."""
    if not manifest.has_run:
        return ["the log records no run settings (step, scheme, seed)"]
    sc = rf.scenario
    issues = []
    for name, attr in _RUN_FIELDS.items():
        if attr in skip:
            continue
        if name in manifest.unreadable:
            issues.append(f"run {attr}: the log's value {manifest.unreadable[name]!r} cannot "
                          "be read")
            continue
        logged = getattr(manifest, name)
        if logged is not None and not same(logged, getattr(sc, attr)):
            issues.append(f"run {attr}: log {logged!r} (as run), file {getattr(sc, attr)!r}")
    stop = manifest.stop_s
    if stop is not None and "duration" not in skip and not same(stop, sc.stop):
        issues.append(f"run stop time: log {stop!r} s (as run), file {sc.stop!r} s")
    return issues


def _logged_value(text: str):
    """A value of the ``parameters`` record (``repr`` of the value the master set)."""
    if text in ("True", "False"):
        return text == "True"
    try:
        return float(text)
    except ValueError:
        return text


def _components(manifest: RunManifest, metadata: dict) -> list[str]:
    """The FMU instances of the run: those the manifest hashes, or (a log without hashes)
    the components of its signals."""
    return manifest.components or sorted({k.partition(".")[0]
                                          for k in metadata.get(META_SIGNALS) or {}})


_NOMINAL: dict[tuple, dict] = {}


def implied_parameters(rf: RequirementFile, components: list[str]
                       ) -> tuple[dict[str, tuple[Any, str]], dict[str, Any]]:
    """``(implied, default)``: the FMU parameter values (``component.variable`` -> value
    in the FMU's unit, with where it comes from) that the master sets for this file, and
    the values the FMUs hold when it sets nothing (their start values, built from the
    nominal vehicle and design). The master's own functions make both, so this is what a
    run of the file would record."""
    # imported here: the master and the FMU builder are needed only for a log's audit,
    # and importing them costs the command line's start-up time
    from ..master.run import model_parameters
    from ..scenario import scenario_parameters
    from .runs import vehicle_and_design

    key = tuple(components)
    if key not in _NOMINAL:   # the nominal design: once per process
        _NOMINAL[key] = {**_scenario_fmu_defaults(components), **model_parameters(components)}
    default = _NOMINAL[key]
    implied: dict[str, tuple[Any, str]] = {}
    vehicle, design = vehicle_and_design(rf)
    if vehicle is not None or design is not None:
        what = " and ".join(k for k, v in (("vehicle", vehicle), ("design", design)) if v)
        implied.update({k: (v, what) for k, v in
                        model_parameters(components, vehicle, design).items()})
    explicit = set(rf.scenario.parameters)
    for k, v in scenario_parameters(rf.scenario).items():
        if k.partition(".")[0] in components:
            implied[k] = (v, "scenario.parameters" if k in explicit else "scenario")
    return implied, default


def _scenario_fmu_defaults(components: list[str]) -> dict[str, Any]:
    """Start values of the Scenario FMU's parameters (``model_parameters`` leaves that FMU
    out: a run sets its parameters from the scenario). The SSP's parameter values hold
    them all, so a log records them all."""
    from ..fmubuild.builder import model_spec, resolve_vehicle
    from ..system.closed_loop import COMPONENTS
    out: dict[str, Any] = {}
    for inst, model in COMPONENTS.items():
        if model == "Scenario" and inst in components:
            for var in model_spec(model, resolve_vehicle(None)).variables:
                if var.causality == "parameter":
                    out[f"{inst}.{var.name}"] = var.start
    return out


def compare_parameters(manifest: RunManifest, rf: RequirementFile,
                       metadata: dict | None = None) -> list[str]:
    """Each FMU parameter whose value in the log differs from the value the file implies.

    A parameter the run did not set is not in the log's ``parameters`` record: it held the
    FMU's start value, taken to be that of the nominal build (the ``sha256`` record
    identifies the FMUs). ``metadata``: the log's records, for the components of a log
    that hashes no FMU."""
    if manifest.parameters is None:
        return ["the log records no parameter values: they cannot be checked against the file"]
    logged = {k: _logged_value(v) for k, v in manifest.parameters.items()}
    components = _components(manifest, metadata or {}) or sorted(
        {k.partition(".")[0] for k in logged})
    implied, default = implied_parameters(rf, components)
    issues = []
    for name in sorted(set(logged) | set(implied)):
        if name in logged:
            have, have_note = logged[name], ""
        elif name in default:
            have, have_note = default[name], " (not set by the run: the FMU's default)"
        else:
            continue   # not a parameter of these FMUs and not set: nothing ran differently
        if name in implied:
            want, origin = implied[name]
        elif name in default:
            want, origin = default[name], "default"
        else:
            issues.append(f"parameter {name}: log {_fmt(have)}, file does not set it")
            continue
        if not same(have, want):
            issues.append(f"parameter {name}: log {_fmt(have)}{have_note}, file "
                          f"{_fmt(want)} ({origin})")
    return issues


def _fmt(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return f"{float(v):.12g}"
    return repr(v)


def _push_text(push) -> str:
    """A push as the file writes it: ``4 N at 1 s for 0.1 s`` (or ``none``)."""
    if push is None:
        return "none"
    return f"{push.force:g} N at {push.time:g} s for {push.duration:g} s"
