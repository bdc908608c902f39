"""In-memory form of logged signals, shared by the master's result and the log reader."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:   # NumPy only where signals exist: a run without them does without it
    import numpy as np


@dataclass
class Signal:
    """One signal ``component.variable``: sample times ``t`` [s], ``values`` and their ``unit``.

    ``values`` are in ``unit``, the unit the source declares: the FMU's modelDescription unit
    in its FMI spelling (``rpm`` for ``plant.gearbox_speed_rpm``, ``rad`` for
    ``plant.theta``, ``N.m``), or a CSV column's declared unit; not necessarily SI. ``""``:
    dimensionless. The checks of :mod:`verifier.check` convert bounds to this unit.
    ``values`` is float64 for Reals, int64 for Integers and bool for Booleans.
    """

    t: np.ndarray
    values: np.ndarray
    unit: str = ""
    description: str = ""
    type: str = "Real"

    def __len__(self) -> int:
        return len(self.t)

    def at(self, time: float):
        """Value at the communication point nearest to ``time`` [s]."""
        import numpy as np

        i = int(np.argmin(np.abs(self.t - time)))
        return self.values[i]


@dataclass(frozen=True)
class Event:
    """Something that happened during a run: ``kind`` is the stop (``fallen``, ``stopped``),
    ``terminated``, ``error``, ``discard``, ``fatal``, ``warning`` or ``info``; ``time`` is
    the simulation time [s]."""

    time: float
    kind: str
    component: str = ""
    message: str = ""


@dataclass
class LogData:
    """Everything a log holds: ``signals`` by ``component.variable``, ``metadata`` records by
    name (each a str -> str mapping), ``events``, and the end ``status`` of the run
    (``"incomplete"`` when the file has no end record)."""

    signals: dict[str, Signal] = field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    events: list[Event] = field(default_factory=list)
    status: str = "incomplete"
    truncated: bool = False  #: the file ended without a valid footer (a killed writer)

    def __getitem__(self, name: str) -> Signal:
        return self.signals[name]

    @property
    def time_zero_ns(self) -> int:
        """Log time [ns since 1970 UTC] of simulation time 0: the ``time`` record's
        ``zero_ns`` (:mod:`verifier.log.writer`); 0 for a log written before the record
        existed, whose messages are stamped from 0. Signal times ``t`` are the simulation
        time whatever it is."""
        try:
            return int(self.metadata.get("time", {}).get("zero_ns", 0))
        except (TypeError, ValueError):
            return 0
