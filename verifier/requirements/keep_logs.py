"""Which run logs stay on disk (``--keep-logs``): none, the failed runs', the worst runs'
per requirement, or all; logs that are not kept are deleted as the runs finish, so a long
campaign never holds every log."""

from __future__ import annotations

import math
from pathlib import Path

from ..errors import InputError
from .outcomes import RunOutcome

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
        """Record the finished run ``index`` and delete the logs no longer kept."""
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

