"""What running a requirement file produces: one run's verdicts (:class:`RunOutcome`), a
capability search's (:class:`SearchOutcome`) and the whole file's (:class:`FileOutcome`).
These records are what the reports render and ``results.json`` holds."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..log.data import Event
from ..master.status import RunStatus
from .evaluate import RequirementResult
from .loader import RequirementFile

#: run statuses that mean the tool failed (fmi2Error/fmi2Fatal, a master error)
TOOL_FAILURES = tuple(s for s in RunStatus if s.tool_failure)


def event_dict(event: Event) -> dict:
    """An event as ``results.json`` holds it."""
    return {"time": event.time, "kind": event.kind, "message": event.message}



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
    events: list[Event] = field(default_factory=list)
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
        """The record as ``results.json`` holds it."""
        return {"name": self.name, "values": {k: str(v) for k, v in self.values.items()},
                "status": self.status, "passed": self.passed, "log": self.log,
                "log_sha256_without_wallclock": self.log_digest, "end_time": self.end_time,
                "events": [event_dict(e) for e in self.events],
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
        """The record as ``results.json`` holds it."""
        return {k: v for k, v in self.__dict__.items() if k != "wall_times"}



# the whole file


@dataclass
class FileOutcome:
    rf: RequirementFile
    nominal: RunOutcome
    sweep: list[RunOutcome]
    search: SearchOutcome | None
    campaign: Any = None      #: :class:`verifier.requirements.campaign_run.CampaignOutcome`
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
                msg = next((e.message for e in run.events if e.kind in TOOL_FAILURES
                            and e.message), "")
                out.append(f"run '{run.name}' of {self.rf.path} stopped with status "
                           f"{run.status} at t = {run.end_time:g} s" + (f": {msg}" if msg else ""))
        if self.search is not None:
            for e in self.search.evaluations:
                if e["status"] in TOOL_FAILURES:
                    out.append(f"search run {self.search.parameter} = {e['value']:g} "
                               f"{self.search.unit} of {self.rf.path} stopped with status "
                               f"{e['status']}")
        return out

