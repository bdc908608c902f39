"""Run a requirement file: the nominal scenario, its sweep points and its capability search.

Each run is one closed-loop simulation through :func:`verifier.master.simulate`, logged to
MCAP, then evaluated. Points of a sweep and trial values of a search run in parallel worker
processes (``jobs``, default: all cores); each worker re-loads the file, so only paths and
quantity texts cross the process boundary, and results do not depend on ``jobs``.

The search is a parallel bisection: each round evaluates :data:`SEARCH_POINTS` values
evenly spaced inside the current bracket [last pass, first fail] and shrinks the bracket to
the pair around the first failure, until it is no wider than the resolution. The trial
values never depend on ``jobs`` (which only decides how many of them run at once), so a
file gives the same capability on any machine. It assumes that
the set of passing values is an interval starting at ``from`` (true of a tilt or a push
that the controller either recovers or not); a pass found above a failure is recorded as
``non_monotone`` in the result rather than hidden.
"""

from __future__ import annotations

import inspect
import math
import re
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..errors import InputError, ToolError
from .digest import log_content_sha256, sha256_of, write_sha256sums  # noqa: F401
from .evaluate import RequirementResult, evaluate_requirement
from .loader import RequirementFile, load_requirement_file, sweep_points
from .operators import operator


@dataclass
class RunOutcome:
    """One run and its verdicts. ``values`` are the scenario replacements of the point."""

    name: str
    values: dict[str, Any]
    status: str
    results: list[RequirementResult]
    log: str | None = None
    #: SHA-256 of the log without its wall-clock record (:mod:`.digest`): equal for reruns
    log_digest: str | None = None
    end_time: float | None = None
    events: list[dict] = field(default_factory=list)
    traces: dict = field(default_factory=dict, repr=False)   #: name -> (t, values) for plots
    metadata_issues: list[str] = field(default_factory=list)
    log_versions: dict = field(default_factory=dict)   #: tool versions recorded in a log
    #: wall time of the run and its evaluation [s]; not in to_dict (reports stay
    #: reproducible), reported through verifier.report.runinfo.wallclock
    wall_time: float = 0.0

    @property
    def passed(self) -> bool:
        return all(r.passed for r in self.results) and not self.metadata_issues

    def to_dict(self) -> dict:
        return {"name": self.name, "values": {k: str(v) for k, v in self.values.items()},
                "status": self.status, "passed": self.passed, "log": self.log,
                "log_sha256_without_wallclock": self.log_digest, "end_time": self.end_time, "events": self.events,
                "metadata_issues": self.metadata_issues,
                "requirements": [r.to_dict() for r in self.results]}


@dataclass
class SearchOutcome:
    parameter: str
    unit: str
    minimum: float            #: in ``unit``
    resolution: float
    found: float | None       #: largest passing value, in ``unit``; None if 'from' fails
    first_fail: float | None  #: smallest failing value seen above ``found``
    passed: bool
    evaluations: list[dict]   #: {value, passed, status, margins{id: margin}, log}
    non_monotone: bool = False
    text: str = ""
    source: str = ""
    #: run name -> wall time [s] of each search run (not in to_dict, as RunOutcome.wall_time)
    wall_times: dict = field(default_factory=dict)
    complete: bool = True    #: False: interrupted (Ctrl-C); ``found`` is then None

    def to_dict(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k != "wall_times"}




from ..executor import default_jobs  # noqa: E402,F401  (re-exported: older callers)


# --------------------------------------------------------------------------------------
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
    from ..master.default_system import HIFI_SSP_NAME, cached_ssp
    for candidate in (Path("fmus/build") / HIFI_SSP_NAME, FMUS_DIR / "build" / HIFI_SSP_NAME):
        if candidate.is_file():
            return str(candidate)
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
                      ssp: str | None = None, varied: dict[str, Any] | None = None):
    """Call the master with the file's system, vehicle and design overrides (and a campaign
    sample's ``varied`` vehicle and design values)."""
    master = _master()
    kwargs: dict[str, Any] = {"log": log_path}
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


def _event_dicts(events) -> list[dict]:
    out = []
    for e in events or ():
        if isinstance(e, dict):
            out.append({"time": e.get("time", e.get("t")), "kind": e.get("kind", e.get("name")),
                        "message": e.get("message", "")})
        else:
            out.append({"time": getattr(e, "time", None), "kind": getattr(e, "kind", ""),
                        "message": getattr(e, "message", "")})
    return out


def evaluate_signals(rf: RequirementFile, scenario, signals: dict, events, status: str,
                     only: list[str] | None = None, keep_plots: bool = True
                     ) -> list[RequirementResult]:
    ev = _event_dicts(events)
    results = []
    for req in rf.requirements:
        if only is not None and req.id not in only:
            continue
        res = evaluate_requirement(req, signals, ev, start=scenario.start, stop=scenario.stop,
                                   step=scenario.step, status=status)
        if not keep_plots:
            res.plot = {}
        results.append(res)
    return results


def _status_text(status) -> str:
    return str(getattr(status, "value", status) or "ok")


def run_point(rf: RequirementFile, name: str, values: dict, log_path: str | None, *,
              only=None, keep_plots=True, traces: tuple[str, ...] = (),
              ssp: str | None = None) -> RunOutcome:
    """Simulate the file's scenario with ``values`` replaced and evaluate it."""
    started = time.perf_counter()
    models = {k: v for k, v in values.items() if k.startswith(("vehicle.", "design."))}
    fields = {k: v for k, v in values.items() if k not in models}
    scenario = rf.scenario_with(fields) if fields else rf.scenario
    if log_path:
        Path(log_path).parent.mkdir(parents=True, exist_ok=True)
    if models:
        run = simulate_scenario(rf, scenario, log_path, ssp, varied=models)
    else:
        run = simulate_scenario(rf, scenario, log_path, ssp)
    status = _status_text(getattr(run, "status", "ok"))
    events = list(getattr(run, "events", []) or [])
    results = evaluate_signals(rf, scenario, run.signals, events, status, only, keep_plots)
    end = max((float(s.t[-1]) for s in run.signals.values() if len(s.t)), default=None)
    out = RunOutcome(name=name, values=values, status=status, results=results,
                     log=log_path, end_time=end, events=_event_dicts(events))
    if log_path and Path(log_path).exists():
        out.log_digest = log_content_sha256(log_path)
    out.wall_time = time.perf_counter() - started
    from .evaluate import _values_in
    for sig in traces:
        if sig in run.signals:
            s = run.signals[sig]
            # in the unit of the first requirement on this signal (deg rather than rad)
            req = next((r for r in rf.requirements if sig in (r.signal, r.reference)), None)
            values = _values_in(s, req.signal_unit) if req else np.asarray(s.values, float)
            unit = s.unit
            if req is not None and req.unit:
                values, unit = req.value_in_unit(values), req.unit
            out.traces[sig] = (np.asarray(s.t, float)[::10], np.asarray(values)[::10], unit)
    return out


_LOADED: dict[tuple[str, str], RequirementFile] = {}


@dataclass
class _Failure:
    """An InputError/ToolError raised in a worker, carried back to the parent intact."""

    kind: str
    message: str
    file: str | None = None
    line: int | None = None
    field: str | None = None

    def reraise(self):
        if self.kind == "input":
            raise InputError(self.message, file=self.file, line=self.line, field=self.field)
        raise ToolError(self.message)


def _worker(args):
    try:
        return _worker_run(args)
    except InputError as exc:
        return _Failure("input", exc.message, exc.file, exc.line, exc.field)
    except ToolError as exc:
        return _Failure("tool", str(exc))


def _worker_run(args) -> RunOutcome:
    (path, text), name, values, log_path, only, keep_plots, traces, ssp, design = args
    key = (path, text, repr(design))
    rf = _LOADED.get(key)
    if rf is None:  # once per process: parse and bind the text the parent loaded (which
        # need not be a file on disk, and which the file may no longer hold)
        from .loader import requirement_file_from_text
        from .signals import catalog_for
        parsed = requirement_file_from_text(text, path)
        if design is not None:      # verify --design: the parent's design replaces the file's
            from dataclasses import replace
            parsed = replace(parsed, design=design)
        rf = _LOADED[key] = parsed.bind(catalog_for(parsed))
    return run_point(rf, name, values, log_path, only=only, keep_plots=keep_plots,
                     traces=traces, ssp=ssp)


def run_points(rf: RequirementFile, points: list[tuple[str, dict, str | None]], *,
               jobs: int | None = None, only: list[str] | None = None,
               ssp: str | None = None, keep_plots: bool = False,
               progress: Callable[[RunOutcome], None] | None = None,
               executor=None) -> list[RunOutcome]:
    """Run ``(name, scenario values, log path or None)`` points of a bound file as sweep
    points are (on ``executor``, default an :class:`verifier.executor.Executor` of ``jobs``);
    outcomes in the order given."""
    ssp = ssp or resolve_system(rf)
    tasks = [((rf.path, rf.text), name, values, log, only, keep_plots, (), ssp, rf.design)
             for name, values, log in points]
    ex, owned = _executor(executor, jobs, None)
    try:
        return _run_many(tasks, ex, progress)
    finally:
        if owned:
            ex.close()


def run_tasks(tasks: list[tuple], executor, progress: Callable | None = None):
    """Evaluate a batch of closed-loop runs on ``executor`` (:class:`verifier.executor.Executor`).

    Each task is a tuple ``(file, name, values, log, only, keep_plots, traces, ssp, design)``:
    ``file`` an absolute path of a requirement file (each worker loads and binds it once),
    ``name`` the run's name, ``values`` ``{path: value text}`` replacements (sweep paths,
    ``vehicle.<section>.<key>``, ``design.<key>``; see :func:`run_point`), ``log`` an MCAP
    path or None, ``only`` requirement ids to evaluate (None: all), ``keep_plots`` and
    ``traces`` what the reports need (False, () for bulk runs), ``ssp`` the system
    (:func:`resolve_system`), ``design`` the file's design (``rf.design``, or the one of
    ``verify --design``). A run depends on its task alone (put a noise ``seed`` in
    ``values`` to vary it), so the results are the same on any cluster.

    Returns the :class:`verifier.executor.Mapped` whose ``results`` are RunOutcomes in task
    order (``complete`` False after Ctrl-C). ``progress(outcome)`` is called as each run
    arrives. An input or tool error of a run is re-raised here as raised in the worker."""
    def done(i, value):
        if isinstance(value, _Failure):
            value.reraise()
        if progress:
            progress(value)

    return executor.map(_worker, tasks, progress=done)


def _run_many(tasks: list[tuple], executor, progress: Callable | None) -> list[RunOutcome]:
    """All runs or KeyboardInterrupt: for runs that are useless unless all finish."""
    mapped = run_tasks(tasks, executor, progress)
    if not mapped.complete:
        raise KeyboardInterrupt
    return mapped.results


def _slug(values: dict) -> str:
    text = "_".join(f"{k.rpartition('.')[2]}={v}" for k, v in values.items())
    return re.sub(r"[^A-Za-z0-9=._-]+", "", text.replace(" ", ""))


# --------------------------------------------------------------------------------------
# the whole file


@dataclass
class FileOutcome:
    rf: RequirementFile
    nominal: RunOutcome
    sweep: list[RunOutcome]
    search: SearchOutcome | None
    campaign: Any = None      #: :class:`verifier.requirements.campaign.CampaignOutcome`
    complete: bool = True     #: False: interrupted, the outcome holds what finished

    @property
    def passed(self) -> bool:
        return (self.complete and self.nominal.passed and all(p.passed for p in self.sweep)
                and (self.search is None or self.search.passed)
                and (self.campaign is None or self.campaign.passed))

    def tool_failures(self) -> list[str]:
        """Runs an FMU or the master aborted (status error/fatal): a tool failure, not a
        verdict on the controller."""
        out = []
        for run in [self.nominal, *self.sweep]:
            if run.status in TOOL_FAILURES:
                msg = next((e["message"] for e in run.events if e.get("kind") in TOOL_FAILURES
                            and e.get("message")), "")
                out.append(f"run '{run.name}' of {self.rf.path} stopped with status "
                           f"{run.status} at t = {run.end_time:g} s" + (f": {msg}" if msg else ""))
        if self.search is not None:
            for e in self.search.evaluations:
                if e["status"] in TOOL_FAILURES:
                    out.append(f"search run {self.search.parameter} = {e['value']:g} "
                               f"{self.search.unit} of {self.rf.path} stopped with status "
                               f"{e['status']}")
        return out


#: interior trial values per bisection round; fixed (not the worker count) so that the
#: result is the same for every ``jobs``. Each round shrinks the bracket 4-fold.
SEARCH_POINTS = 3

#: run statuses that mean the tool failed (fmi2Error/fmi2Fatal, a master error)
TOOL_FAILURES = ("error", "fatal")


def trace_signals(rf: RequirementFile) -> tuple[str, ...]:
    """Signals kept (decimated) from sweep points for the report's overlay plot."""
    out: list[str] = []
    for r in rf.requirements:
        if operator(r.check).boolean:
            continue  # a Boolean overlay says nothing the table does not
        for name in (r.signal, r.reference):
            if name and name not in out:
                out.append(name)
    out = out[:3]
    for r in rf.requirements:   # the signals a requirement shows with it (show:)
        out += [n for n in getattr(r, "show", ()) if n not in out]
    return tuple(out)


KEEP_LOGS = ("none", "failed", "worst", "all")
#: runs kept per requirement by ``--keep-logs worst`` (besides every failed run)
WORST_KEPT = 5


def _margin_key(outcome: RunOutcome, rid: str) -> float:
    """Sort key of a run for requirement ``rid``: its margin, a failure without one first."""
    for r in outcome.results:
        if r.id == rid:
            if r.margin is None:
                return -math.inf if not r.passed else math.inf
            return float(r.margin)
    return math.inf


def kept_runs(outcomes: dict[int, RunOutcome], mode: str, worst: int = WORST_KEPT) -> set[int]:
    """Indices of the runs whose logs ``--keep-logs mode`` keeps: none, failed (every failed
    run), worst (failed ones and, per requirement, the ``worst`` runs of lowest margin; ties
    by index), all. Once a run drops out of a requirement's worst ones it never comes back
    as more runs arrive, so logs can be deleted as the runs finish."""
    if mode == "all":
        return set(outcomes)
    if mode == "none":
        return set()
    keep = {i for i, o in outcomes.items() if not o.passed}
    if mode == "worst":
        ids = {r.id for o in outcomes.values() for r in o.results}
        for rid in sorted(ids):
            ranked = sorted(outcomes, key=lambda i: (_margin_key(outcomes[i], rid), i))
            keep.update(ranked[:worst])
    return keep


class LogKeeper:
    """Deletes the logs of finished runs that ``--keep-logs`` does not keep, as they arrive
    (so a long campaign never holds every log on disk); the outcome of a deleted log keeps
    its digest and gets ``log = None``."""

    def __init__(self, mode: str):
        if mode not in KEEP_LOGS:
            raise InputError(f"--keep-logs must be one of {', '.join(KEEP_LOGS)}, got '{mode}'",
                             field="--keep-logs")
        self.mode = mode
        self.outcomes: dict[int, RunOutcome] = {}

    @property
    def writes_logs(self) -> bool:
        return self.mode != "none"

    def add(self, index: int, outcome: RunOutcome) -> None:
        self.outcomes[index] = outcome
        keep = kept_runs(self.outcomes, self.mode)
        doomed = []
        for i, o in self.outcomes.items():
            if i not in keep and o.log:
                doomed.append(o.log)
                o.log = None
        # the outcomes forget their logs before the files go: a Ctrl-C landing in between
        # leaves a file too many on disk, never a report naming a log that is gone
        for log in doomed:
            Path(log).unlink(missing_ok=True)


def _executor(executor, jobs, scheduler):
    """(executor, owned): the caller's, or a new one this call must close."""
    if executor is not None:
        return executor, False
    from ..executor import Executor
    return Executor(jobs=jobs, scheduler=scheduler), True


def run_file(rf: RequirementFile, out_dir: str | Path, *, jobs: int | None = None,
             progress: Callable[[str], None] | None = None, ssp: str | None = None,
             scheduler: str | None = None, executor=None, keep_logs: str = "worst",
             samples: int | None = None) -> FileOutcome:
    """Nominal run, sweep points, search and campaign of a bound requirement file; logs
    under ``out_dir/runs/``. ``ssp``: the system to run (default :func:`resolve_system`).
    Runs go through ``executor`` (:class:`verifier.executor.Executor`; default one made of
    ``jobs`` and ``scheduler``). ``keep_logs``: which logs of sweep, search and campaign
    runs stay (:func:`kept_runs`; the nominal run's always does). ``samples`` overrides the
    campaign's sample count. Ctrl-C during the sweep, search or campaign returns what
    finished, with ``complete = False``."""
    ex, owned = _executor(executor, jobs, scheduler)
    try:
        return _run_file(rf, out_dir, ex, progress, ssp, keep_logs, samples)
    finally:
        if owned:
            ex.close()


def _run_file(rf, out_dir, ex, progress, ssp, keep_logs, samples) -> FileOutcome:
    ssp = ssp or resolve_system(rf)
    runs = (Path(out_dir) / "runs").absolute()
    say = progress or (lambda msg: None)
    traces = trace_signals(rf)
    keeper = LogKeeper(keep_logs)
    path = str(Path(rf.path).absolute())   # workers may run elsewhere (another cwd)

    def task(name, values, only=None, keep=True, log=True):
        log_path = str(runs / f"{name}.mcap") if log else None
        return ((path, rf.text), name, values, log_path, only, keep, traces, ssp,
                rf.design)

    nominal = _run_many([task("nominal", {})], ex, None)[0]
    say(f"{rf.stem}: nominal {'pass' if nominal.passed else 'FAIL'}")
    points = sweep_points(rf.sweep) if rf.sweep else []
    tasks = [task(f"sweep-{i:03d}-{_slug(v)}", v, log=keeper.writes_logs)
             for i, v in enumerate(points)]
    total = len(tasks)
    count = [0]

    def tick(i, outcome: RunOutcome):
        keeper.add(i, outcome)
        count[0] += 1
        verdict = "pass" if outcome.passed else "FAIL"
        say(f"[{count[0]}/{total}] {rf.stem}: {outcome.name} {verdict}")

    complete = True
    sweep: list[RunOutcome] = []
    if tasks:
        mapped = ex.map(_worker, tasks, progress=lambda i, v: tick(i, _checked(v)))
        sweep = [o for o, d in zip(mapped.results, mapped.done) if d]
        complete = mapped.complete
    search = campaign = None
    if rf.search and complete:
        search = run_search(rf, runs, executor=ex, progress=say, ssp=ssp, keep_logs=keep_logs)
        complete = search.complete
    if getattr(rf, "campaign", None) is not None and complete:
        from .campaign import run_campaign
        campaign = run_campaign(rf, runs, executor=ex, progress=say, ssp=ssp,
                                keep_logs=keep_logs, samples=samples)
        complete = campaign.complete
    # the whole-file SHA-256 of each log changes with every rerun (wall-clock record): kept
    # beside the logs, not in the reports
    logs = [o.log for o in [nominal, *sweep] if o.log]
    logs += [e["log"] for e in (search.evaluations if search else ()) if e.get("log")]
    logs += [o.log for o in (campaign.outcomes if campaign else ()) if o is not None and o.log]
    write_sha256sums(runs, logs)
    return FileOutcome(rf, nominal, sweep, search, campaign=campaign, complete=complete)


def _checked(value):
    if isinstance(value, _Failure):
        value.reraise()
    return value


def run_search(rf: RequirementFile, runs_dir: Path, *, executor,
               progress: Callable[[str], None] | None = None, ssp: str | None = None,
               keep_logs: str = "worst") -> SearchOutcome:
    s = rf.search
    assert s is not None
    from ..units import ureg
    scale = ureg.Quantity(1.0, s.unit_text).to_base_units().magnitude \
        if s.unit_text not in ("", "1") else 1.0
    # SI -> the unit the file used, for texts and reports
    to_unit = (lambda x: x / scale)
    say = progress or (lambda msg: None)
    evaluations: dict[float, dict] = {}
    wall_times: dict[str, float] = {}
    name_of: dict[float, str] = {}
    keeper = LogKeeper(keep_logs)
    runs_by_value: dict[float, RunOutcome] = {}
    path = str(Path(rf.path).absolute())

    class _Stopped(Exception):
        pass

    def evaluate(values_si: list[float]):
        fresh = [v for v in values_si if v not in evaluations]
        tasks = []
        for v in fresh:
            text = f"{to_unit(v):.12g} {s.unit_text}"
            name = name_of[v] = f"search-{_slug({s.parameter: text})}"
            log = str(Path(runs_dir).absolute() / f"{name}.mcap") if keeper.writes_logs else None
            tasks.append(((path, rf.text), name, {s.parameter: text}, log, s.requirements,
                          False, (), ssp, rf.design))
        mapped = executor.map(_worker, tasks)
        for v, out, done in zip(fresh, mapped.results, mapped.done):
            if not done:
                continue
            out = _checked(out)
            # keep-logs ranks the search's runs in value order (deterministic, whatever the
            # order in which rounds finish)
            runs_by_value[v] = out
            evaluations[v] = {"value": to_unit(v), "passed": out.passed, "status": out.status,
                              "margins": {r.id: r.margin for r in out.results},
                              "failed": [r.id for r in out.results if not r.passed],
                              "log": out.log,
                              "log_sha256_without_wallclock": out.log_digest}
            wall_times[name_of[v]] = out.wall_time
            say(f"search {s.parameter} = {to_unit(v):.6g} {s.unit}: "
                f"{'pass' if out.passed else 'FAIL'}")
        if not mapped.complete:
            raise _Stopped
        return [evaluations[v]["passed"] for v in values_si]

    try:
        outcome = _bisect(s, evaluate, to_unit)
    except _Stopped:
        outcome = SearchOutcome(parameter=s.parameter, unit=s.unit, minimum=to_unit(s.minimum),
                                resolution=to_unit(s.resolution), found=None, first_fail=None,
                                passed=False, evaluations=[], text=s.text, source=s.source,
                                complete=False)
    # which logs stay: ranked once at the end, in value order
    ordered = sorted(runs_by_value)
    for i, v in enumerate(ordered):
        keeper.add(i, runs_by_value[v])
    for v in ordered:
        evaluations[v]["log"] = runs_by_value[v].log
    outcome.evaluations = [evaluations[v] for v in ordered]
    outcome.wall_times = wall_times
    return outcome


def _bisect(s, evaluate, to_unit) -> SearchOutcome:
    lo, hi = s.low, s.high
    ok_lo, ok_hi = evaluate([lo, hi])
    non_monotone = False
    if not ok_lo:
        found, first_fail = None, lo
    elif ok_hi:
        found, first_fail = hi, None
    else:
        while hi - lo > s.resolution * (1 + 1e-9):
            n = SEARCH_POINTS
            trial = [lo + (hi - lo) * (k + 1) / (n + 1) for k in range(n)]
            verdicts = evaluate(trial)
            new_lo, new_hi = lo, hi
            for v, ok in zip(trial, verdicts):
                if ok:
                    new_lo = v
                else:
                    new_hi = v
                    break
            if any(ok for v, ok in zip(trial, verdicts) if v > new_hi):
                non_monotone = True
            lo, hi = new_lo, new_hi
        found, first_fail = lo, hi
    passed = found is not None and found >= s.minimum - 1e-12
    return SearchOutcome(parameter=s.parameter, unit=s.unit, minimum=to_unit(s.minimum),
                         resolution=to_unit(s.resolution),
                         found=None if found is None else to_unit(found),
                         first_fail=None if first_fail is None else to_unit(first_fail),
                         passed=bool(passed),
                         evaluations=[], non_monotone=non_monotone, text=s.text,
                         source=s.source)
