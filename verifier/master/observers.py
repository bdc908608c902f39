"""Observers of a run: they watch, the algorithm steps (libcosim's observer interface).

The master calls, in this order:

* :meth:`Observer.started` before the FMUs are initialised (the plan, the parameter values
  and the run settings are known);
* :meth:`Observer.event` for each event (warnings, failures, the stop);
* :meth:`Observer.chunk` after each chunk of communication points: rows ``0 .. rows-1`` of
  every component's chunk arrays (``plan.chunk[type]``, ``[outputs..., inputs...]``) hold
  the points ``k0 .. k0+rows-1``, at ``t_k = t0 + k h``;
* :meth:`Observer.ended` once, with the ``end`` record (status, message, end time), or with
  ``discard=True`` when the run was refused before its first step (bad input: no output
  should be left behind).

An observer only reads: it must not change the buffers or the chunk arrays. A campaign that
only evaluates requirements attaches its own observer (``simulate(..., observers=[...],
record=False)``) and pays for nothing else. The one thing an observer may ask of the run is
to stop (``run.request_stop(reason)``): :class:`StopWhenDecided` does, for a run that is
only evaluated, once a judge says every verdict is decided.
"""

from __future__ import annotations

from .plan import TYPES


class Observer:
    """Base class: every hook does nothing."""

    def started(self, run) -> None:
        """Called once before the first step of ``run``."""
        pass

    def event(self, run, event) -> None:
        """Called for each ``event`` of ``run`` (its time in s)."""
        pass

    def chunk(self, run, k0: int, rows: int) -> None:
        """Called when ``rows`` communication points from index ``k0`` are in the plans' chunk
        buffers (values in SI units)."""
        pass

    def ended(self, run, end: dict, discard: bool = False) -> None:
        """Called once after ``run`` with its ``end`` summary; ``discard`` when its output is to be
        thrown away."""
        pass


class Recorder(Observer):
    """Keeps every communication point in memory (``RunResult.signals``): arrays
    preallocated for the whole run."""

    def __init__(self):
        self.record: dict[str, dict] = {}   #: NumPy arrays

    @staticmethod
    def row_bytes(plan) -> int:
        return plan.row_bytes()

    def started(self, run) -> None:
        """Preallocates the arrays of every component's fields for the ``run.n + 1`` points."""
        import numpy as np   # here: a run without observers of its points does without

        from .plan import _NP
        for p in run.plans:
            self.record[p.name] = {t: np.zeros((run.n + 1, p.chunk[t].shape[1]), dtype=_NP[t])
                                   for t in TYPES}

    def chunk(self, run, k0: int, rows: int) -> None:
        """Copies the chunk's ``rows`` points into the arrays from index ``k0``."""
        for p in run.plans:
            rec = self.record[p.name]
            for t in TYPES:
                if p.chunk[t].shape[1]:
                    rec[t][k0:k0 + rows] = p.chunk[t][:rows]

    def signals(self, run, n_rows: int) -> dict:
        """The first ``n_rows`` recorded points as ``{'component.variable': Signal}``, time in s,
        values in each variable's (SI) unit."""
        import numpy as np   # here: a run without observers of its points does without

        from ..log.data import Signal

        out = {}
        t_axis = run.t0 + np.arange(max(n_rows, 0)) * run.h
        for p in run.plans:
            col = {t: 0 for t in TYPES}
            rec = self.record[p.name]
            for v, causality in p.fields():
                arr = rec[v.type][:max(n_rows, 0), col[v.type]]
                col[v.type] += 1
                out[f"{p.name}.{v.name}"] = Signal(
                    t=t_axis, values=arr.copy(), unit=v.unit or "",
                    description=v.description or "", type=v.type)
        return out


class LogObserver(Observer):
    """Streams the run into an MCAP log (:class:`verifier.log.writer.LogWriter`)."""

    def __init__(self, writer):
        self.writer = writer
        self.channels = {}

    def started(self, run) -> None:
        """Writes the run's metadata and one channel per component."""
        from ..log.writer import Field

        run.write_metadata(self.writer)
        for p in run.plans:
            fields = [Field(v.name, v.type, v.unit or "", v.description or "", causality)
                      for v, causality in p.fields()]
            self.channels[p.name] = self.writer.channel(p.name, fields)

    def event(self, run, event) -> None:
        """Logs ``event`` (its time in s)."""
        self.writer.event(event.time, event.kind, event.component, event.message)

    def chunk(self, run, k0: int, rows: int) -> None:
        """Writes the chunk's ``rows`` points from index ``k0`` to the log."""
        # the ctypes chunk storage as it is: the compiled record fill reads it without NumPy
        channels = [(self.channels[p.name], p.chunk_store) for p in run.plans]
        self.writer.write_chunk(run.t0, run.h, k0, rows,
                                [(ch, chunk["Real"], chunk["Integer"], chunk["Boolean"])
                                 for ch, chunk in channels])

    def ended(self, run, end: dict, discard: bool = False) -> None:
        """Closes the log with the ``end`` summary, or discards it."""
        if discard:
            self.writer.discard()
        else:
            self.writer.close(end)


class StopWhenDecided(Observer):
    """Keeps the signals ``names`` (``component.variable``) as they arrive and, after each
    chunk, asks ``judge(signals, events, new)`` whether the run may stop: ``signals`` maps
    each name to a :class:`verifier.log.data.Signal` of every point so far (time in s, the
    variable's unit), ``events`` is the run's event list, ``new`` the index of the first
    point that arrived with this chunk. When the judge says yes the run ends after this chunk
    (``run.request_stop(reason)``, status ``decided``). Names the system lacks are left out
    of ``signals``. Decisions fall on chunk boundaries (fixed by the run, not by the number
    of workers), so a stopped run is the same on any machine."""

    def __init__(self, names, judge, reason: str = "every verdict decided"):
        self.names, self.judge, self.reason = list(names), judge, reason
        self.columns: dict[str, tuple] = {}
        self.data: dict = {}   #: NumPy arrays
        self.t, self.k = None, 0

    def started(self, run) -> None:
        """Finds each signal's chunk column and preallocates its ``run.n + 1`` points."""
        import numpy as np   # here: a run without observers of its points does without

        from .plan import _NP
        wanted = set(self.names)
        for p in run.plans:
            col = {t: 0 for t in TYPES}
            for v, _ in p.fields():
                name = f"{p.name}.{v.name}"
                if name in wanted:
                    self.columns[name] = (p, v.type, col[v.type], v)
                    self.data[name] = np.zeros(run.n + 1, dtype=_NP[v.type])
                col[v.type] += 1
        self.t = run.t0 + np.arange(run.n + 1) * run.h
        self.k = 0

    def chunk(self, run, k0: int, rows: int) -> None:
        """Copies the chunk's points of the watched signals and asks the judge."""
        for name, (p, typ, c, _) in self.columns.items():
            self.data[name][k0:k0 + rows] = p.chunk[typ][:rows, c]
        self.k = k0 + rows
        if run.stop_reason is not None or not rows:
            return
        if self.judge(self.signals(), run.events, k0):
            run.request_stop(self.reason)

    def signals(self) -> dict:
        """The watched signals of every point so far, as the recorder gives them
        (``{'component.variable': Signal}``, time in s, values in the variable's unit): what
        a run that is only evaluated needs, without recording the rest (``record=False``)."""
        from ..log.data import Signal
        k = self.k
        return {name: Signal(t=self.t[:k], values=self.data[name][:k], unit=v.unit or "",
                             description=v.description or "", type=typ)
                for name, (_, typ, _, v) in self.columns.items()}
