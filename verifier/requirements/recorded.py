"""A recorded run as evaluation input: what the log readers (:mod:`.mcap_log`,
:mod:`.csv_log`) hand to the evaluation."""

from __future__ import annotations

from dataclasses import dataclass, field

from .signals import SignalCatalog


@dataclass
class RecordedRun:
    signals: dict
    events: list
    status: str
    catalog: SignalCatalog
    metadata: dict = field(default_factory=dict)
    issues: list[str] = field(default_factory=list)   #: metadata mismatches
    kind: str = "mcap"
    #: names ``scenario.parameters`` may use (None: the signal catalogue)
    parameters: SignalCatalog | None = None
