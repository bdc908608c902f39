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
import os
import re
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..errors import InputError, ToolError
from .digest import log_content_sha256, sha256_of, write_sha256sums  # noqa: F401
from .evaluate import RequirementResult, evaluate_requirement
from .loader import RequirementFile, load_requirement_file, sweep_points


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

    def to_dict(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k != "wall_times"}




def default_jobs() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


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
    from ..build.builder import FMUS_DIR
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
        design = design_controller(vehicle or vehicle_from_overrides(None),
                                   design_inputs_from_mapping(rf.design, node=rf.node,
                                                              path="design"))
    return vehicle, design


def simulate_scenario(rf: RequirementFile, scenario, log_path: str | None,
                      ssp: str | None = None):
    """Call the master with the file's system, vehicle and design overrides."""
    master = _master()
    kwargs: dict[str, Any] = {"log": log_path}
    params = inspect.signature(master.simulate).parameters
    if ssp is not None or rf.system is not None:
        kwargs["ssp"] = ssp or system_ssp(rf.system)
    for key in ("vehicle", "design"):
        if getattr(rf, key) is not None and key not in params:
            raise InputError(f"{key} overrides are not supported by this master",
                             file=rf.path, line=rf.node.line(key), field=key)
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
    scenario = rf.scenario_with(values) if values else rf.scenario
    if log_path:
        Path(log_path).parent.mkdir(parents=True, exist_ok=True)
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
        from .signals import default_catalog
        parsed = requirement_file_from_text(text, path)
        if design is not None:      # verify --design: the parent's design replaces the file's
            from dataclasses import replace
            parsed = replace(parsed, design=design)
        rf = _LOADED[key] = parsed.bind(default_catalog(parsed.system))
    return run_point(rf, name, values, log_path, only=only, keep_plots=keep_plots,
                     traces=traces, ssp=ssp)


def run_points(rf: RequirementFile, points: list[tuple[str, dict, str | None]], *,
               jobs: int | None = None, only: list[str] | None = None,
               ssp: str | None = None, keep_plots: bool = False,
               progress: Callable[[RunOutcome], None] | None = None) -> list[RunOutcome]:
    """Run ``(name, scenario values, log path or None)`` points of a bound file in parallel
    processes, as sweep points are; outcomes in the order given."""
    ssp = ssp or resolve_system(rf)
    tasks = [((rf.path, rf.text), name, values, log, only, keep_plots, (), ssp, rf.design)
             for name, values, log in points]
    return _run_many(tasks, jobs or default_jobs(), progress)


def _run_many(tasks: list[tuple], jobs: int, progress: Callable | None) -> list[RunOutcome]:
    """Run worker tasks, in processes when jobs > 1; results in task order."""
    results: list[RunOutcome | None] = [None] * len(tasks)

    def done(i, value):
        if isinstance(value, _Failure):
            value.reraise()
        results[i] = value
        if progress:
            progress(value)

    if jobs <= 1 or len(tasks) == 1:
        for i, task in enumerate(tasks):
            done(i, _worker(task))
        return results  # type: ignore[return-value]
    import multiprocessing as mp
    ctx = mp.get_context("spawn" if os.name != "posix" else "fork")
    with ProcessPoolExecutor(max_workers=min(jobs, len(tasks)), mp_context=ctx) as pool:
        futures = [pool.submit(_worker, t) for t in tasks]
        for i, fut in enumerate(futures):
            try:
                done(i, fut.result())
            except BaseException:
                for f in futures:
                    f.cancel()
                raise
    return results  # type: ignore[return-value]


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

    @property
    def passed(self) -> bool:
        return (self.nominal.passed and all(p.passed for p in self.sweep)
                and (self.search is None or self.search.passed))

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
        if r.check == "no_event":
            continue  # a Boolean overlay says nothing the table does not
        for name in (r.signal, r.reference):
            if name and name not in out:
                out.append(name)
    out = out[:3]
    for r in rf.requirements:   # the signals a requirement shows with it (show:)
        out += [n for n in getattr(r, "show", ()) if n not in out]
    return tuple(out)


def run_file(rf: RequirementFile, out_dir: str | Path, *, jobs: int | None = None,
             progress: Callable[[str], None] | None = None, ssp: str | None = None
             ) -> FileOutcome:
    """Nominal run, sweep points and search of a bound requirement file; logs under
    ``out_dir/runs/``. ``ssp``: the system to run (default :func:`resolve_system`)."""
    jobs = jobs or default_jobs()
    ssp = ssp or resolve_system(rf)
    runs = Path(out_dir) / "runs"
    say = progress or (lambda msg: None)
    traces = trace_signals(rf)

    def task(name, values, only=None, keep=True):
        return ((rf.path, rf.text), name, values, str(runs / f"{name}.mcap"), only, keep,
                traces, ssp, rf.design)

    points = sweep_points(rf.sweep) if rf.sweep else []
    tasks = [task("nominal", {})]
    tasks += [task(f"sweep-{i:03d}-{_slug(v)}", v) for i, v in enumerate(points)]
    total = len(tasks)
    done = [0]

    def tick(outcome: RunOutcome):
        done[0] += 1
        verdict = "pass" if outcome.passed else "FAIL"
        say(f"[{done[0]}/{total}] {rf.stem}: {outcome.name} {verdict}")

    outcomes = _run_many(tasks, jobs, tick)
    search = run_search(rf, runs, jobs=jobs, progress=say, ssp=ssp) if rf.search else None
    # the whole-file SHA-256 of each log changes with every rerun (wall-clock record): kept
    # beside the logs, not in the reports
    logs = [o.log for o in outcomes if o.log]
    logs += [e["log"] for e in (search.evaluations if search else ()) if e.get("log")]
    write_sha256sums(runs, logs)
    return FileOutcome(rf, outcomes[0], outcomes[1:], search)


def run_search(rf: RequirementFile, runs_dir: Path, *, jobs: int,
               progress: Callable[[str], None] | None = None, ssp: str | None = None
               ) -> SearchOutcome:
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

    def evaluate(values_si: list[float]):
        fresh = [v for v in values_si if v not in evaluations]
        tasks = []
        for v in fresh:
            text = f"{to_unit(v):.12g} {s.unit_text}"
            name = name_of[v] = f"search-{_slug({s.parameter: text})}"
            tasks.append(((rf.path, rf.text), name, {s.parameter: text},
                          str(runs_dir / f"{name}.mcap"),
                          s.requirements, False, (), ssp, rf.design))
        for v, out in zip(fresh, _run_many(tasks, jobs, None)):
            evaluations[v] = {"value": to_unit(v), "passed": out.passed, "status": out.status,
                              "margins": {r.id: r.margin for r in out.results},
                              "failed": [r.id for r in out.results if not r.passed],
                              "log": out.log,
                              "log_sha256_without_wallclock": out.log_digest}
            wall_times[name_of[v]] = out.wall_time
            say(f"search {s.parameter} = {to_unit(v):.6g} {s.unit}: "
                f"{'pass' if out.passed else 'FAIL'}")
        return [evaluations[v]["passed"] for v in values_si]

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
                         evaluations=[evaluations[v] for v in sorted(evaluations)],
                         non_monotone=non_monotone, text=s.text, source=s.source,
                         wall_times=wall_times)
