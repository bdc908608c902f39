"""Running a robustness campaign (:mod:`.campaign` parses it): the samples as run tasks on
an executor, and the statistics of their verdicts (pass-probability interval, margin
percentiles, worst samples, sensitivity ranking)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .campaign import WORST_LISTED, Campaign
from .operators import operator
from .statistics import clopper_pearson, margin_percentiles, rank_correlations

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
        """The record as ``results.json`` holds it."""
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
        """The record as ``results.json`` holds it."""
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
                          "passed": o.passed, "status": o.status, "end_time": o.end_time,
                          "log": o.log,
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
                 samples: int | None = None, simulator: Callable | None = None
                 ) -> CampaignOutcome:
    """Run the campaign of ``rf`` on ``executor``; logs (as ``keep_logs`` keeps them) under
    ``runs_dir``. ``samples`` overrides the file's count; ``simulator`` as
    :class:`~verifier.requirements.tasks.RunTask`'s."""
    from .keep_logs import LogKeeper
    from .tasks import RunTask, checked, run_task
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
        tasks.append(RunTask.of(rf, name, v, file=path, log=log, keep_plots=False, ssp=ssp,
                                simulator=simulator))
    say = progress or (lambda msg, **kw: None)
    expect = getattr(progress, "expect", None)
    if expect is not None:
        expect(n)
    t0 = time.monotonic()
    count = [0, 0]

    def tick(i, value):
        out = checked(value)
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

    mapped = executor.map(run_task, tasks, progress=tick)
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
