"""Requirements DSL: load, bind to the FMUs' signals, run and evaluate with margins.

API::

    rf = load_requirement_file("requirements/sine_tracking.yaml")   # schema + units
    outcome, info = verify_file(rf, "reports/sine_tracking")          # simulate + evaluate
    outcome, info = verify_file(rf, out, log="run.mcap")              # or a recorded run
    outcome.passed, outcome.nominal.results[0].margin

The check operators with units (a Signal and quantities: ``always(run["plant.theta"],
below="5 deg", absolute=True)``) are :mod:`verifier.check`'s, re-exported here; on plain
arrays in one unit they are in :mod:`verifier.requirements.checks`.
"""

from __future__ import annotations

from pathlib import Path

from .checks import CheckResult
from .evaluate import RequirementResult, evaluate_requirement
from .loader import RequirementFile, load_requirement_file, requirement_file_from_text
from .digest import log_content_sha256, sha256_of
from .runs import FileOutcome, RunOutcome, SearchOutcome, run_file

from .operators import OPERATORS

#: the operators with units (a Signal, bounds as quantities, bare numbers in the signal's
#: unit: see verifier.check), loaded on use (verifier.check imports this package); the
#: operators on plain arrays are in .checks
_UNIT_AWARE = tuple(n for op in OPERATORS.values() for n in op.unit_api())


def __getattr__(name):
    if name in _UNIT_AWARE:
        from .. import check
        return getattr(check, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = ["load_requirement_file", "requirement_file_from_text", "verify_file",
           "evaluate_log", "RequirementFile", "RequirementResult", "FileOutcome",
           "RunOutcome", "SearchOutcome", "CheckResult", *_UNIT_AWARE,
           "evaluate_requirement", "run_file"]


def evaluate_log(rf: RequirementFile, log: str | Path) -> FileOutcome:
    """Evaluate ``rf`` on a recorded run (.mcap or .csv) instead of simulating."""
    from .logs import read_recorded
    from .runs import evaluate_signals
    rec = read_recorded(log, rf)
    rf.bind(rec.catalog, rec.parameters)
    results = evaluate_signals(rf, rf.scenario, rec.signals, rec.events, rec.status)
    ends = [float(s.t[-1]) for s in rec.signals.values() if len(s.t)]
    nominal = RunOutcome(name="log", values={}, status=rec.status, results=results,
                         log=str(log), log_digest=log_content_sha256(log),
                         end_time=max(ends, default=None),
                         events=list(rec.events), metadata_issues=rec.issues,
                         log_versions=dict(rec.metadata.get("versions") or {}))
    return FileOutcome(rf, nominal, [], None)


def verify_file(rf: RequirementFile, out_dir: str | Path, *, log: str | Path | None = None,
                jobs: int | None = None, progress=None, scheduler: str | None = None,
                executor=None, keep_logs: str = "worst", samples: int | None = None
                ) -> tuple[FileOutcome, dict]:
    """Simulate (or read ``log``) and evaluate every requirement, sweep point, search and
    campaign of ``rf``; logs go to ``out_dir/runs``. Returns the outcome and the report
    options. Execution options as :func:`verifier.requirements.runs.run_file`."""
    if log is not None:
        if rf.sweep or rf.search or rf.campaign:
            if progress:
                progress(f"{rf.stem}: sweep, search and campaign need simulations; a log gives "
                         "only the nominal run")
        outcome = evaluate_log(rf, log)
        # a given log is an input: its whole-file SHA-256 is the same on every rerun
        return outcome, {"mode": "log", "log": str(log), "log_sha256": sha256_of(log)}
    from .signals import catalog_for
    rf.bind(catalog_for(rf))
    outcome = run_file(rf, out_dir, jobs=jobs, progress=progress, scheduler=scheduler,
                       executor=executor, keep_logs=keep_logs, samples=samples)
    return outcome, {"mode": "simulation"}
