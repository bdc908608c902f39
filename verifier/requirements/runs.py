"""Run a requirement file: the nominal scenario, its sweep points, its capability search and
its campaign.

Each run is one closed-loop simulation through :func:`verifier.master.simulate`, logged to
MCAP, then evaluated (:mod:`.single_run`). Points of a sweep, trial values of a search
(:mod:`.capability`) and campaign samples run as :class:`~.tasks.RunTask` s on an executor
(worker processes, ``jobs`` default: all cores); each worker re-loads the file, so only the
task crosses the process boundary, and results do not depend on ``jobs``. Which logs stay is
:mod:`.keep_logs`'s; the records produced are :mod:`.outcomes`'.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from ..executor import default_jobs  # noqa: F401  (re-exported: older callers)
from .capability import SEARCH_POINTS, run_search, slug  # noqa: F401
from .digest import log_content_sha256, sha256_of, write_sha256sums  # noqa: F401
from .keep_logs import KEEP_LOGS, WORST_KEPT, LogKeeper, kept_runs  # noqa: F401
from .loader import RequirementFile, sweep_points
from .operators import operator
from .outcomes import (TOOL_FAILURES, FileOutcome, RunOutcome,  # noqa: F401
                       SearchOutcome, event_dict)
from .single_run import (evaluate_signals, resolve_system, run_point,  # noqa: F401
                         simulate_scenario, system_ssp, varied_vehicle_and_design,
                         vehicle_and_design)
from .tasks import (RunTask, checked, executor_for, run_all, run_points,  # noqa: F401
                    run_task, run_tasks)

_worker = run_task   # the name older callers (benchmarks) use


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
        out += [n for n in r.show if n not in out]
    return tuple(out)


def run_file(rf: RequirementFile, out_dir: str | Path, *, jobs: int | None = None,
             progress: Callable[[str], None] | None = None, ssp: str | None = None,
             scheduler: str | None = None, executor=None, keep_logs: str = "worst",
             samples: int | None = None, simulator: Callable | None = None) -> FileOutcome:
    """Nominal run, sweep points, search and campaign of a bound requirement file; logs
    under ``out_dir/runs/``. ``ssp``: the system to run (default :func:`resolve_system`).
    Runs go through ``executor`` (:class:`verifier.executor.Executor`; default one made of
    ``jobs`` and ``scheduler``). ``keep_logs``: which logs of sweep, search and campaign
    runs stay (:func:`kept_runs`; the nominal run's always does). ``samples`` overrides the
    campaign's sample count. ``simulator``: a stand-in for the closed loop (tests), as
    :func:`~verifier.requirements.single_run.run_point` takes it. Ctrl-C during the sweep,
    search or campaign returns what finished, with ``complete = False``."""
    ex, owned = executor_for(executor, jobs, scheduler)
    try:
        return _run_file(rf, out_dir, ex, progress, ssp, keep_logs, samples, simulator)
    finally:
        if owned:
            ex.close()


def _run_file(rf, out_dir, ex, progress, ssp, keep_logs, samples, simulator) -> FileOutcome:
    ssp = ssp or resolve_system(rf)
    runs = (Path(out_dir) / "runs").absolute()
    say = progress or (lambda msg: None)
    traces = trace_signals(rf)
    keeper = LogKeeper(keep_logs)
    path = str(Path(rf.path).absolute())   # workers may run elsewhere (another cwd)

    def task(name, values, log=True):
        return RunTask.of(rf, name, values, file=path,
                          log=str(runs / f"{name}.mcap") if log else None, traces=traces,
                          ssp=ssp, simulator=simulator)

    nominal = run_all([task("nominal", {})], ex, None)[0]
    say(f"{rf.stem}: nominal {'pass' if nominal.passed else 'FAIL'}")
    points = sweep_points(rf.sweep) if rf.sweep else []
    tasks = [task(f"sweep-{i:03d}-{slug(v)}", v, log=keeper.writes_logs)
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
        mapped = ex.map(run_task, tasks, progress=lambda i, v: tick(i, checked(v)))
        sweep = [o for o, d in zip(mapped.results, mapped.done) if d]
        complete = mapped.complete
    search = campaign = None
    if rf.search and complete:
        search = run_search(rf, runs, executor=ex, progress=say, ssp=ssp, keep_logs=keep_logs,
                            simulator=simulator)
        complete = search.complete
    if rf.campaign is not None and complete:
        from .campaign_run import run_campaign
        campaign = run_campaign(rf, runs, executor=ex, progress=say, ssp=ssp,
                                keep_logs=keep_logs, samples=samples, simulator=simulator)
        complete = campaign.complete
    # the whole-file SHA-256 of each log changes with every rerun (wall-clock record): kept
    # beside the logs, not in the reports
    logs = [o.log for o in [nominal, *sweep] if o.log]
    logs += [e["log"] for e in (search.evaluations if search else ()) if e.get("log")]
    logs += [o.log for o in (campaign.outcomes if campaign else ()) if o is not None and o.log]
    write_sha256sums(runs, logs)
    return FileOutcome(rf, nominal, sweep, search, campaign=campaign, complete=complete)
