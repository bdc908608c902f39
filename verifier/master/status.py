"""The two status vocabularies of a run, as enums: what an FMI call returned
(:class:`FmiStatus`) and how a run ended (:class:`RunStatus`).

FMI calls return bare integers (``fmi2Status``); the hot loop keeps comparing them as
integers (``if st:``) and converts to :class:`FmiStatus` only when one is not OK. A run's
status travels as text through logs (the end record), ``results.json`` and reports, so
:class:`RunStatus` is a :class:`~enum.StrEnum`: its members equal, format and serialise as
their text (``RunStatus.COMPLETED == "completed"``), and text read back from a file becomes
a member with ``RunStatus(text)``.
"""

from __future__ import annotations

from enum import IntEnum, StrEnum

__all__ = ["FmiStatus", "RunStatus"]


class RunStatus(StrEnum):
    """How a run ended.

    Clean ends (:attr:`clean`): ``completed`` (the whole duration), ``fallen`` / ``stopped``
    (a declared stop output became true), ``terminated`` (a component ended the simulation:
    fmi2Discard with fmi2Terminated), ``decided`` (an observer stopped a run that was only
    evaluated once every verdict was decided: the early stop); ``ok`` for a recorded run that carries no status (a
    CSV log). Failures: ``discard``, ``error`` and ``fatal`` (the FMI status that stopped the
    run; ``error`` also for the master itself) and ``incomplete`` (a log without its end
    record: the writer was killed).
    """

    OK = "ok"
    COMPLETED = "completed"
    FALLEN = "fallen"
    STOPPED = "stopped"
    TERMINATED = "terminated"
    DECIDED = "decided"
    DISCARD = "discard"
    ERROR = "error"
    FATAL = "fatal"
    INCOMPLETE = "incomplete"

    @property
    def clean(self) -> bool:
        """The run ended as the system or the scenario meant it to (no failure)."""
        return self in _CLEAN

    @property
    def tool_failure(self) -> bool:
        """An FMU or the master failed (fmi2Error, fmi2Fatal, a master error): the run says
        nothing about the requirements."""
        return self in (RunStatus.ERROR, RunStatus.FATAL)


_CLEAN = frozenset({RunStatus.OK, RunStatus.COMPLETED, RunStatus.FALLEN, RunStatus.STOPPED,
                    RunStatus.TERMINATED, RunStatus.DECIDED})


class FmiStatus(IntEnum):
    """``fmi2Status`` (fmi2FunctionTypes.h)."""

    OK = 0
    WARNING = 1
    DISCARD = 2
    ERROR = 3
    FATAL = 4
    PENDING = 5

    @property
    def fmi_name(self) -> str:
        """The C spelling: ``fmi2OK``, ``fmi2Discard``..."""
        return "fmi2" + ("OK" if self is FmiStatus.OK else self.name.capitalize())

    @property
    def run_status(self) -> RunStatus:
        """The status of a run stopped by a call returning this (Discard or worse; an
        asynchronous fmi2Pending, which this master never asks for, counts as an error)."""
        return _RUN_STATUS.get(self, RunStatus.ERROR)


_RUN_STATUS = {FmiStatus.DISCARD: RunStatus.DISCARD, FmiStatus.ERROR: RunStatus.ERROR,
               FmiStatus.FATAL: RunStatus.FATAL}
