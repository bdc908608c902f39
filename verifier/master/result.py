"""The outcome of a run (:func:`verifier.master.simulate`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..log.data import Event, Signal
from ..names import did_you_mean
from .status import RunStatus


@dataclass
class RunResult:
    """Outcome of :func:`simulate`.

    ``signals`` by ``component.variable`` (time grid t0 + k h up to where the run stopped);
    ``status`` is ``completed``, ``fallen``, ``terminated`` (a component ended the simulation:
    fmi2Discard with fmi2Terminated), ``discard``, ``error`` or ``fatal``; ``events``
    lists what happened (fallen, FMU errors and warnings); ``fmu_time`` is the wall time
    spent inside FMU calls when ``profile=True``.
    """

    signals: dict[str, Signal]
    status: RunStatus
    events: list[Event]
    scheme: str
    order: list[str]
    step: float
    start: float
    end_time: float
    steps: int
    message: str = ""
    log: Path | None = None
    ssp: Path | None = None
    wall_time: float = 0.0
    fmu_time: float | None = None
    parameters: dict[str, Any] = field(default_factory=dict)
    #: CPU time [s] of the stepping loop, the observers' chunk work included (benchmarks)
    loop_cpu: float = 0.0

    def __getitem__(self, name: str) -> Signal:
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(f"no signal {name!r}{did_you_mean(name, self.signals)}") from None

    @property
    def ok(self) -> bool:
        return RunStatus(self.status).clean and self.status != RunStatus.OK
