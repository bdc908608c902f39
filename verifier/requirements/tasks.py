"""Runs as tasks for an executor: a :class:`RunTask` says everything one run needs (the
file's text, the point's values, where its log goes, what to evaluate), a worker process
loads and binds the file once and runs the task (:func:`run_task`, reusing the FMU instances
of the process's previous runs, :mod:`verifier.master.pool`), and errors raised there come
back to the parent intact.

Only the task crosses the process boundary, and a run depends on its task alone, so the
results are the same on any cluster and for any number of workers.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from ..errors import InputError, ToolError
from .loader import RequirementFile
from .outcomes import RunOutcome
from .single_run import resolve_system, run_point


@dataclass(frozen=True)
class RunTask:
    """One closed-loop run of a requirement file.

    ``file`` is the absolute path of the requirement file and ``text`` the text the parent
    loaded (which need not be on disk, and which the file may no longer hold); ``name`` the
    run's name; ``values`` ``{path: value text}`` replacements (sweep paths,
    ``vehicle.<section>.<key>``, ``design.<key>``; see
    :func:`verifier.requirements.single_run.run_point`); ``log`` an MCAP path or None;
    ``only`` the requirement ids to evaluate (None: all); ``keep_plots`` and ``traces`` what
    the reports need (False, () for bulk runs); ``early_stop`` the mode of
    :mod:`.early_stop` (a run that is only evaluated may stop once its verdicts are
    decided; default the file's ``early_stop``); ``ssp`` the system
    (:func:`~verifier.requirements.single_run.resolve_system`); ``design`` the file's design
    (``rf.design``, or the one of ``verify --design``); ``simulator`` a stand-in for the
    closed loop (tests; None: the master)."""

    file: str
    text: str
    name: str
    values: dict[str, Any]
    log: str | None = None
    only: list[str] | None = None
    keep_plots: bool = True
    traces: tuple[str, ...] = ()
    ssp: str | None = None
    design: Any = None
    simulator: Callable | None = None
    early_stop: str = "final"

    @classmethod
    def of(cls, rf: RequirementFile, name: str, values: dict[str, Any], **options) -> "RunTask":
        """The task of a run of the bound file ``rf`` (its path, text and design)."""
        options.setdefault("design", rf.design)
        options.setdefault("early_stop", rf.early_stop)
        options.setdefault("file", rf.path)
        return cls(text=rf.text, name=name, values=values, **options)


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


def run_task(task: RunTask):
    """Run ``task`` (in a worker process): its :class:`RunOutcome`, or the input or tool
    error it raised as a record the parent re-raises (:func:`checked`)."""
    try:
        return _run(task)
    except InputError as exc:
        return _Failure("input", exc.message, exc.file, exc.line, exc.field)
    except ToolError as exc:
        return _Failure("tool", str(exc))


_worker = run_task   # the name older callers (benchmarks) use


def _run(task: RunTask) -> RunOutcome:
    key = (task.file, task.text, repr(task.design))
    rf = _LOADED.get(key)
    if rf is None:  # once per process: parse and bind the text the parent loaded (which
        # need not be a file on disk, and which the file may no longer hold)
        from .loader import requirement_file_from_text
        from .signals import catalog_for
        parsed = requirement_file_from_text(task.text, task.file)
        if task.design is not None:   # verify --design: the parent's design replaces the file's
            from dataclasses import replace
            parsed = replace(parsed, design=task.design)
        rf = _LOADED[key] = parsed.bind(catalog_for(parsed))
    from ..master.pool import reusing
    with reusing():   # the FMU instances of the last run of this process, reset
        return run_point(rf, task.name, task.values, task.log, only=task.only,
                         keep_plots=task.keep_plots, traces=task.traces, ssp=task.ssp,
                         simulator=task.simulator, early_stop=task.early_stop)


def run_points(rf: RequirementFile, points: list[tuple[str, dict, str | None]], *,
               jobs: int | None = None, only: list[str] | None = None,
               ssp: str | None = None, keep_plots: bool = False,
               progress: Callable[[RunOutcome], None] | None = None,
               executor=None) -> list[RunOutcome]:
    """Run ``(name, scenario values, log path or None)`` points of a bound file as sweep
    points are (on ``executor``, default an :class:`verifier.executor.Executor` of ``jobs``);
    outcomes in the order given."""
    ssp = ssp or resolve_system(rf)
    tasks = [RunTask.of(rf, name, values, log=log, only=only, keep_plots=keep_plots, ssp=ssp)
             for name, values, log in points]
    ex, owned = executor_for(executor, jobs, None)
    try:
        return run_all(tasks, ex, progress)
    finally:
        if owned:
            ex.close()


def run_tasks(tasks: list[RunTask], executor, progress: Callable | None = None):
    """Evaluate a batch of closed-loop runs (:class:`RunTask`) on ``executor``
    (:class:`verifier.executor.Executor`).

    Returns the :class:`verifier.executor.Mapped` whose ``results`` are RunOutcomes in task
    order (``complete`` False after Ctrl-C). ``progress(outcome)`` is called as each run
    arrives. An input or tool error of a run is re-raised here as raised in the worker."""
    def done(i, value):
        checked(value)
        if progress:
            progress(value)

    return executor.map(run_task, tasks, progress=done)


def run_all(tasks: list[RunTask], executor, progress: Callable | None) -> list[RunOutcome]:
    """All runs or KeyboardInterrupt: for runs that are useless unless all finish."""
    mapped = run_tasks(tasks, executor, progress)
    if not mapped.complete:
        raise KeyboardInterrupt
    return mapped.results


def executor_for(executor, jobs, scheduler):
    """(executor, owned): the caller's, or a new one this call must close."""
    if executor is not None:
        return executor, False
    from ..executor import Executor
    return Executor(jobs=jobs, scheduler=scheduler), True


def checked(value):
    """``value``, a run's outcome; an error the run raised in its worker is raised here."""
    if isinstance(value, _Failure):
        value.reraise()
    return value

