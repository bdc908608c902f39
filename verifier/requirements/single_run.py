"""One closed-loop run of a requirement file: the system it runs on, the vehicle and design
it is given, the simulation through :func:`verifier.master.simulate` (logged to MCAP) and
the evaluation of its requirements."""

from __future__ import annotations

import inspect
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..errors import InputError, ToolError
from ..master.status import RunStatus
from .digest import log_content_sha256
from .evaluate import RequirementResult, evaluate_requirement, values_in
from .loader import RequirementFile
from .outcomes import RunOutcome

# one run


def _master():
    try:
        from ..master import run as master
    except ImportError as exc:
        raise ToolError(f"the co-simulation master is not available: {exc}") from None
    return master


def resolve_system(rf: RequirementFile) -> str:
    """The SSP a file runs on: its ``system``, or the default closed loop (built once here,
    in the parent process, so that worker processes do not each build the FMUs)."""
    if rf.system is not None:
        return system_ssp(rf.system)
    return str(_master().default_ssp())


def system_ssp(system: str) -> str:
    """The SSP path of a file's ``system``: a path as it is, ``hifi`` the closed loop on
    PlantHiFi (``fmus/build/BalancingRobotHiFi.ssp`` if ``verify build`` wrote it, else built
    once into the cache folder with the default one)."""
    from .loader import NAMED_SYSTEMS
    if system not in NAMED_SYSTEMS:
        return system
    from ..fmubuild.builder import FMUS_DIR
    from ..system.default_system import HIFI_SSP_NAME, cached_ssp
    for candidate in (Path("fmus/build") / HIFI_SSP_NAME, FMUS_DIR / "build" / HIFI_SSP_NAME):
        if candidate.is_file():
            return str(candidate.resolve())  # workers may run in another folder
    return str(cached_ssp(name=HIFI_SSP_NAME))


def vehicle_and_design(rf: RequirementFile):
    """``(vehicle, design)`` the master is given for the file's ``vehicle:`` and
    ``design:`` overrides (None where the file has none). Also used to check a log's
    recorded parameter values against the file (:mod:`.logs`)."""
    vehicle = design = None
    if rf.vehicle is not None:
        from .loader import vehicle_from_overrides
        vehicle = vehicle_from_overrides(rf.vehicle, rf.node)
    if rf.design is not None:
        from ..design import design_controller
        from ..design.inputs import design_inputs_from_mapping
        from .loader import vehicle_from_overrides
        from ..design import DesignError
        try:
            design = design_controller(vehicle or vehicle_from_overrides(None),
                                       design_inputs_from_mapping(rf.design, node=rf.node,
                                                                  path="design"))
        except DesignError as exc:
            # the file's design: block (with its vehicle) has no solution: point at it
            raise InputError(exc.message, file=str(rf.path), line=rf.node.line("design"),
                             field="design") from None
    return vehicle, design


def varied_vehicle_and_design(rf: RequirementFile, varied: dict[str, Any]):
    """``(vehicle, design)`` of a campaign sample that varies ``vehicle.<section>.<key>`` or
    ``design.<key>`` values. A varied vehicle changes the plant and the sensors only: the
    controller keeps the gains designed on the file's nominal vehicle (robustness of that
    design). A varied design input re-derives the gains, on the nominal vehicle."""
    from ..design import design_controller
    from ..design.inputs import design_inputs_from_mapping
    from .loader import vehicle_from_overrides
    nominal_vehicle = vehicle_from_overrides(rf.vehicle, rf.node) if rf.vehicle is not None \
        else vehicle_from_overrides(None)
    vehicle_changes = {k[len("vehicle."):]: v for k, v in varied.items()
                       if k.startswith("vehicle.")}
    design_changes = {k[len("design."):]: v for k, v in varied.items()
                      if k.startswith("design.")}
    vehicle = None
    if vehicle_changes:
        if isinstance(rf.vehicle, str):
            from ..yamlfile import load_yaml
            base = load_yaml(rf.vehicle).value
        else:
            base = {sec: dict(e) if isinstance(e, dict) else e
                    for sec, e in (rf.vehicle or {}).items()}
        for key, value in vehicle_changes.items():
            section, _, name = key.partition(".")
            base.setdefault(section, {})[name] = value
        vehicle = vehicle_from_overrides(base, None)
    mapping = dict(rf.design or {})
    for key, value in design_changes.items():
        name, _, idx = key.partition(".")
        if idx:   # one entry of a list input (x_max.<i>)
            from ..design.inputs import DesignInputs, _KEYS
            current = mapping.get(name)
            if current is None:
                units = _KEYS[name][1]
                current = [f"{x!r} {u}" for x, u in zip(getattr(DesignInputs(), name), units)]
            current = list(current)
            current[int(idx)] = value
            mapping[name] = current
        else:
            mapping[name] = value
    inputs = design_inputs_from_mapping(mapping, path="design")
    key = (rf.path, repr(sorted(mapping.items(), key=str)))
    design = _DESIGNS.get(key)
    if design is None:
        design = _DESIGNS[key] = design_controller(nominal_vehicle, inputs)
        if len(_DESIGNS) > 64:
            _DESIGNS.pop(next(iter(_DESIGNS)))
    return vehicle, design


#: designs of this process, by file and design inputs (a campaign that varies only the
#: vehicle designs once per worker)
_DESIGNS: dict = {}


def simulate_scenario(rf: RequirementFile, scenario, log_path: str | None,
                      ssp: str | None = None, varied: dict[str, Any] | None = None,
                      observers=None, record: bool = True):
    """Call the master with the file's system, vehicle and design overrides (and a campaign
    sample's ``varied`` vehicle and design values); ``observers`` watch the run; ``record``
    False keeps no signal in the result (the observers keep what they need)."""
    master = _master()
    kwargs: dict[str, Any] = {"log": log_path}
    if observers:
        kwargs["observers"] = observers
    if not record:
        kwargs["record"] = False
    params = inspect.signature(master.simulate).parameters
    if ssp is not None or rf.system is not None:
        kwargs["ssp"] = ssp or system_ssp(rf.system)
    for key in ("vehicle", "design"):
        if getattr(rf, key) is not None and key not in params:
            raise InputError(f"{key} overrides are not supported by this master",
                             file=rf.path, line=rf.node.line(key), field=key)
    if varied:
        vehicle, design = varied_vehicle_and_design(rf, varied)
    else:
        vehicle, design = vehicle_and_design(rf)
    if vehicle is not None:
        kwargs["vehicle"] = vehicle
    if design is not None:
        kwargs["design"] = design
    return master.simulate(scenario, **kwargs)




def evaluate_signals(rf: RequirementFile, scenario, signals: dict, events, status: str,
                     only: list[str] | None = None, keep_plots: bool = True,
                     decisions: dict[str, str] | None = None) -> list[RequirementResult]:
    """The results of the file's requirements (or of the ids in ``only``) on one run's
    ``signals`` and ``events`` (:class:`verifier.log.Event`); ``keep_plots`` False drops
    the plot arrays (bulk runs); ``decisions``: requirement id -> the early decision of a
    run that stopped early (:mod:`.early_stop`)."""
    results = []
    for req in rf.requirements:
        if only is not None and req.id not in only:
            continue
        res = evaluate_requirement(req, signals, events, start=scenario.start, stop=scenario.stop,
                                   step=scenario.step, status=status,
                                   decided=(decisions or {}).get(req.id))
        if not keep_plots:
            res.plot = {}
        results.append(res)
    return results


def run_point(rf: RequirementFile, name: str, values: dict, log_path: str | None, *,
              only=None, keep_plots=True, traces: tuple[str, ...] = (),
              ssp: str | None = None, simulator: Callable | None = None,
              early_stop: str = "off") -> RunOutcome:
    """Simulate the file's scenario with ``values`` replaced and evaluate it.

    ``simulator(rf, scenario, log_path, ssp, varied=...)`` returns the
    :class:`verifier.master.RunResult` of a run (default :func:`simulate_scenario`; a test
    gives a stand-in for the closed loop). ``early_stop`` (:mod:`.early_stop`'s modes)
    applies to a run that is only evaluated: no log, no traces, no plots, the master."""
    simulate = simulator or simulate_scenario
    started = time.perf_counter()
    models = {k: v for k, v in values.items() if k.startswith(("vehicle.", "design."))}
    fields = {k: v for k, v in values.items() if k not in models}
    scenario = rf.scenario_with(fields) if fields else rf.scenario
    judge = None
    if log_path is None and not traces and not keep_plots and simulator is None:
        from .early_stop import judge_for
        judge = judge_for(rf, scenario, only, early_stop)
    if judge is not None:   # only evaluated: may stop once every verdict is decided
        from ..master.observers import StopWhenDecided
        watch = StopWhenDecided(judge.signals, judge)
        # and nothing but the requirements' signals is kept: the watcher has them, so the
        # run records nothing (a 30 s run's record is 11 MB, a signal 0.24 MB)
        simulate = lambda *a, **kw: simulate_scenario(  # noqa: E731
            *a, observers=[watch], record=False, **kw)
    if log_path:
        Path(log_path).parent.mkdir(parents=True, exist_ok=True)
    if models:
        run = simulate(rf, scenario, log_path, ssp, varied=models)
    else:
        run = simulate(rf, scenario, log_path, ssp)
    status = RunStatus(run.status)
    events = list(run.events)
    decided = judge.decisions if judge is not None and status == RunStatus.DECIDED else None
    signals = watch.signals() if judge is not None else run.signals
    results = evaluate_signals(rf, scenario, signals, events, status, only, keep_plots, decided)
    end = max((float(s.t[-1]) for s in signals.values() if len(s.t)), default=None)
    if end is None and judge is not None and watch.k:   # none of its signals in the system
        end = float(run.end_time)
    out = RunOutcome(name=name, values=values, status=status, results=results,
                     log=log_path, end_time=end, events=events)
    if log_path and Path(log_path).exists():
        out.log_digest = log_content_sha256(log_path)
    out.wall_time = time.perf_counter() - started
    for sig in traces:
        if sig in run.signals:
            s = run.signals[sig]
            # in the unit of the first requirement on this signal (deg rather than rad)
            req = next((r for r in rf.requirements if sig in (r.signal, r.reference)), None)
            values = values_in(s, req.signal_unit) if req else np.asarray(s.values, float)
            unit = s.unit
            if req is not None and req.unit:
                values, unit = req.value_in_unit(values), req.unit
            out.traces[sig] = (np.asarray(s.t, float)[::10], np.asarray(values)[::10], unit)
    return out

