"""The capability search of a requirement file (``search:``): a parallel bisection.

Each round evaluates :data:`SEARCH_POINTS` values evenly spaced inside the current bracket
[last pass, first fail] and shrinks the bracket to the pair around the first failure, until
it is no wider than the resolution. The trial values never depend on the number of workers
(which only decides how many of them run at once), so a file gives the same capability on
any machine. It assumes that the set of passing values is an interval starting at ``from``
(true of a tilt or a push that the controller either recovers or not); a pass found above
a failure is recorded as ``non_monotone`` in the result rather than hidden.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Callable

from .keep_logs import LogKeeper
from .loader import RequirementFile
from .outcomes import RunOutcome, SearchOutcome
from .tasks import RunTask, checked, run_task


#: interior trial values per bisection round; fixed (not the worker count) so that the
#: result is the same for every ``jobs``. Each round shrinks the bracket 4-fold.
SEARCH_POINTS = 3


def slug(values: dict) -> str:
    """A file-name-safe text of a point's values (``theta=10deg``)."""
    text = "_".join(f"{k.rpartition('.')[2]}={v}" for k, v in values.items())
    return re.sub(r"[^A-Za-z0-9=._-]+", "", text.replace(" ", ""))


def run_search(rf: RequirementFile, runs_dir: Path, *, executor,
               progress: Callable[[str], None] | None = None, ssp: str | None = None,
               keep_logs: str = "worst", simulator: Callable | None = None) -> SearchOutcome:
    """Bisect the file's ``search:`` parameter on ``executor``; logs in ``runs_dir`` as
    ``keep_logs`` says. ``simulator`` as :class:`~verifier.requirements.tasks.RunTask`'s."""
    s = rf.search
    assert s is not None
    from ..units import convert, ureg
    scale = convert(1.0, s.unit_text, str(ureg.Quantity(1.0, s.unit_text).to_base_units().units)) \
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
            name = name_of[v] = f"search-{slug({s.parameter: text})}"
            log = str(Path(runs_dir).absolute() / f"{name}.mcap") if keeper.writes_logs else None
            tasks.append(RunTask.of(rf, name, {s.parameter: text}, file=path, log=log,
                                    only=s.requirements, keep_plots=False, ssp=ssp,
                                    simulator=simulator))
        mapped = executor.map(run_task, tasks)
        for v, out, done in zip(fresh, mapped.results, mapped.done):
            if not done:
                continue
            out = checked(out)
            # keep-logs ranks the search's runs in value order (deterministic, whatever the
            # order in which rounds finish)
            runs_by_value[v] = out
            evaluations[v] = {"value": to_unit(v), "passed": out.passed, "status": out.status,
                              "end_time": out.end_time,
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
