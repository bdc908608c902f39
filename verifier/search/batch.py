"""Evaluate a batch of points: the one place where a search meets the simulator.

A search (falsification, tuning) asks for margins at a batch of points and gets them back
in the order it asked; it never knows how the runs are executed. :class:`RunPathEvaluator`
runs them through the requirement runner's parallel workers
(:func:`verifier.requirements.runs.run_points`), so a point is simulated exactly as a sweep
point is, and the results do not depend on the number of workers.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Protocol, Sequence

from .robustness import robustness, run_margins


@dataclass
class PointResult:
    """One evaluated point: its scenario values, the run's verdicts and margins."""

    values: dict[str, str]
    passed: bool                       #: every requirement of the evaluation holds
    margins: dict[str, float]          #: requirement id -> normalised margin
    raw_margins: dict[str, float | None] = field(default_factory=dict)  #: in each unit
    units: dict[str, str] = field(default_factory=dict)
    failed: list[str] = field(default_factory=list)
    status: str = "ok"
    log: str | None = None

    @property
    def robustness(self) -> float:
        return robustness(self.margins)


class BatchEvaluator(Protocol):
    def __call__(self, points: Sequence[dict[str, str]]) -> list[PointResult]: ...


class RunPathEvaluator:
    """Simulate each point of a batch with the file's scenario, in parallel processes.

    ``only``: the requirement ids that count (default: all). ``log_dir``: keep each run's
    MCAP log there (default: no logs). ``executor``: the
    :class:`verifier.executor.Executor` the runs go to (default: a new one per batch). Points are numbered across calls, so log names are
    unique for one evaluator."""

    def __init__(self, rf, *, jobs: int | None = None, only: list[str] | None = None,
                 log_dir: str | Path | None = None, ssp: str | None = None,
                 progress: Callable[[PointResult], None] | None = None, prefix: str = "run",
                 executor=None):
        from ..requirements.runs import default_jobs, resolve_system
        self.rf = rf
        self.jobs = jobs or default_jobs()
        self.only = only
        self.log_dir = None if log_dir is None else Path(log_dir)
        self.ssp = ssp or resolve_system(rf)
        self.progress = progress
        self.prefix = prefix
        self.executor = executor   # a verifier.executor.Executor; None: one per batch
        self.count = 0

    def __call__(self, points: Sequence[dict[str, str]]) -> list[PointResult]:
        from ..requirements.runs import run_points
        names = [f"{self.prefix}-{self.count + i + 1:05d}" for i in range(len(points))]
        self.count += len(points)
        logs = [None if self.log_dir is None else str(self.log_dir / f"{n}.mcap") for n in names]
        out = []

        def tick(outcome):
            if self.progress:
                self.progress(outcome)

        outcomes = run_points(self.rf, list(zip(names, points, logs)), jobs=self.jobs,
                              only=self.only, ssp=self.ssp, progress=tick,
                              executor=self.executor)
        for values, o in zip(points, outcomes):
            out.append(PointResult(values=dict(values), passed=o.passed,
                                   margins=run_margins(self.rf, o.results),
                                   raw_margins={r.id: r.margin for r in o.results},
                                   units={r.id: r.unit for r in o.results},
                                   failed=[r.id for r in o.results if not r.passed],
                                   status=o.status, log=o.log))
        return out
