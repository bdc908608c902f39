"""Early stop of a run that is only evaluated: the run ends as soon as every verdict is
decided, and says so.

A run is *only evaluated* when nothing of it but its verdicts is kept: no log is written and
no trace or plot is kept for a report figure (capability-search, campaign, falsification and
tuning runs without logs; ``--keep-logs none``). The master's
:class:`~verifier.master.observers.StopWhenDecided` observer hands the requirements' signals
to a :class:`Judge` after every chunk of steps; the judge asks each requirement's operator
(:meth:`~verifier.requirements.operators.base.CheckOperator.decide`) whether the data so far
decide it, and the run stops (status ``decided``, event "stopped early at t = ... s: every
verdict decided") once all are. Modes (``verify --early-stop``):

* ``final`` (the default): stop only when every requirement is decided with its verdict,
  margin and worst time final (:data:`~.operators.base.FINAL`): a ``no_event`` that
  occurred, a window that has ended, a non-finite sample, an ``eventually`` whose every
  entry candidate is known. Nothing a report gives as a result can differ from the full
  run's; only the run's end time, its status and its event say that it stopped.
* ``verdicts``: stop once every verdict is decided. A violated ``always``/``never``/
  ``tracks``/``settles`` then reports the margin on the data up to the stop, of which the
  full run's is at most (UPPER); a passed ``eventually``, at least (LOWER); the message says
  which. Margin percentiles, rankings, sensitivities and robustness values read from such
  runs are not the full runs', so this mode is asked for, never the default.
* ``off``: every run goes to its end.

Decisions fall on the master's chunk boundaries, fixed by the run and not by the number of
workers: a run stops at the same point on any machine.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from ..errors import InputError
from .evaluate import decide_requirement, values_in
from .operators.base import FINAL

#: the ``--early-stop`` modes; the first is the default
MODES = ("final", "verdicts", "off")
DEFAULT = MODES[0]


def check_mode(mode: str, field: str = "--early-stop") -> str:
    """``mode`` if it is one of :data:`MODES`, else an InputError naming ``field``."""
    if mode not in MODES:
        raise InputError(f"{field} must be one of {', '.join(MODES)}, got '{mode}'",
                         field=field)
    return mode


class Judge:
    """Decides, chunk by chunk, whether every requirement of ``requirements`` is decided on
    a run from ``start`` to ``stop`` [s] (``mode`` ``final`` or ``verdicts``).
    ``decisions`` maps each decided requirement id to its decision; a decision never goes
    back (an operator decides only what the rest of the run cannot change), and a margin
    that becomes final later is upgraded to FINAL."""

    def __init__(self, requirements, *, start: float, stop: float, mode: str = DEFAULT):
        self.requirements = list(requirements)
        self.start, self.stop, self.mode = start, stop, check_mode(mode)
        self.decisions: dict[str, str] = {}
        self._seen: dict[str, int] = {}   #: requirement id -> points handed to it so far
        #: (signal, unit) -> (values converted so far, how many): each point once
        self._converted: dict[tuple[str, str], tuple[np.ndarray, int]] = {}

    @property
    def signals(self) -> list[str]:
        """The signals (and references) the requirements read, each once."""
        out: list[str] = []
        for r in self.requirements:
            out += [n for n in (r.signal, r.reference) if n and n not in out]
        return out

    def __call__(self, signals: dict, events, new: int) -> bool:
        """True when the run may stop: every requirement is decided as the mode needs.

        The first requirement found not decided enough ends the call (the run goes on
        whatever the others say) and is asked first next time. Each requirement is handed
        the points it has not seen yet (rather than those from ``new``, the chunk's first),
        so one skipped now misses nothing."""
        for req in list(self.requirements):
            if not self._enough(self.decisions.get(req.id)):
                d = decide_requirement(req, signals, events, self._seen.get(req.id, 0),
                                       start=self.start, stop=self.stop,
                                       values=self._values(signals, req))
                sig = signals.get(req.signal)
                self._seen[req.id] = len(sig.t) if sig is not None else 0
                if d == FINAL or (d is not None and req.id not in self.decisions):
                    self.decisions[req.id] = d   # kept; only FINAL replaces UPPER/LOWER
                if not self._enough(self.decisions.get(req.id)):
                    self.requirements.remove(req)   # pending: asked first next time
                    self.requirements.insert(0, req)
                    return False
        return True

    def _enough(self, decision: str | None) -> bool:
        return decision == FINAL if self.mode == "final" else decision is not None

    def _values(self, signals: dict, req) -> np.ndarray | None:
        """The requirement's signal in its unit, every point so far; the points that
        arrived since the last call are the only ones converted."""
        sig = signals.get(req.signal)
        if sig is None:
            return None
        key = (req.signal, req.signal_unit)
        done, n = self._converted.get(key, (np.empty(0), 0))
        k = len(sig.t)
        if len(done) < k:
            grown = np.empty(max(k, 2 * len(done)))
            grown[:n] = done[:n]
            done = grown
        done[n:k] = values_in(SimpleNamespace(values=np.asarray(sig.values)[n:k],
                                              unit=sig.unit), req.signal_unit)
        self._converted[key] = (done, k)
        return done[:k]


def judge_for(rf, scenario, only, mode: str) -> Judge | None:
    """The judge of a run of ``rf``'s ``scenario`` evaluating the ids ``only`` (None: all),
    or None when ``mode`` is ``off`` or there is nothing to judge."""
    if check_mode(mode) == "off":
        return None
    reqs = [r for r in rf.requirements if only is None or r.id in only]
    if not reqs:
        return None
    return Judge(reqs, start=scenario.start, stop=scenario.stop, mode=mode)
