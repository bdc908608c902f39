"""Evaluate the requirements of a file on the signals of one run (simulated or logged).

Signals arrive in the unit of their source (the FMU's declared unit, a CSV's declared
unit); each is converted to the unit the requirement was bound to, the operator of
:mod:`verifier.requirements.operators` runs, and the margin is expressed in the requirement's
own unit (the unit its tolerance or bound was written in: cm, deg, rpm).

A run that stopped early (status ``decided``, :mod:`.early_stop`) is evaluated on the data
up to its stop like any run, except that a requirement whose verdict was decided there is
not failed for the data ending before its window: its verdict is the full run's, and its
message says that the run stopped early and, unless the margin is final, which way the full
run's margin can differ from the one measured (:data:`~.operators.base.UPPER`, ``LOWER``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..master.status import RunStatus
from ..units import convert
from .loader import Requirement, RequirementFile
from .operators import Unavailable, operator
from .operators.base import FINAL, LOWER, UPPER

#: what a stopped run's message adds for a decision whose margin is not final
_NOT_FINAL = {UPPER: "the full run's margin is at most this",
              LOWER: "the full run's margin is at least this"}


@dataclass
class RequirementResult:
    """Verdict of one requirement on one run; margin and plot arrays in ``unit``."""

    id: str
    text: str
    source: str
    check: str
    signal: str
    reference: str | None
    passed: bool
    margin: float | None
    unit: str
    worst_time: float | None
    message: str
    line: int | None = None
    plot: dict = field(default_factory=dict, repr=False)
    details: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """The record as ``results.json`` holds it."""
        return {"id": self.id, "text": self.text, "source": self.source, "check": self.check,
                "signal": self.signal, "reference": self.reference, "passed": self.passed,
                "margin": _num(self.margin), "unit": self.unit,
                "worst_time": _num(self.worst_time), "message": self.message,
                "line": self.line, "details": {k: _num(v) if isinstance(v, float) else v
                                               for k, v in self.details.items()}}

    def margin_text(self) -> str:
        """The margin with its unit (``+1.2 cm``), ``—`` when there is none."""
        if self.margin is None:
            return "—"
        return f"{self.margin:+.4g} {self.unit}".rstrip()


def _num(x):
    """A float for JSON; non-finite -> None (never a sentinel that reads like a number)."""
    if x is None:
        return None
    x = float(x)
    return x if np.isfinite(x) else None


def values_in(signal, unit: str) -> np.ndarray:
    """The signal's values in ``unit`` (pint text; '' = dimensionless)."""
    values = np.asarray(signal.values, dtype=float)
    src = getattr(signal, "unit", "") or ""
    if _norm(src) == _norm(unit):
        return values
    return values * convert(1.0, src, unit)


_values_in = values_in   # older name


def _norm(u: str) -> str:
    return (u or "").replace(" ", "")


def requirement_window(req: Requirement, *, start: float, stop: float) -> dict:
    """The requirement's window {start, stop} [s] in a run from ``start`` to ``stop``."""
    return dict(start=req.params.get("from", start), stop=req.params.get("until", stop))


def decide_requirement(req: Requirement, signals: dict, events, new: int, *, start: float,
                       stop: float, values: np.ndarray | None = None) -> str | None:
    """The operator's early decision (:meth:`~.operators.base.CheckOperator.decide`) on the
    data of a run so far: ``signals`` as for :func:`evaluate_requirement`, every point up
    to now, those from index ``new`` new since the last call; ``start``/``stop`` [s] are
    the run's; ``values`` the signal's values in ``req.signal_unit`` if the caller has them.
    None (pending) while the signal is missing."""
    sig = signals.get(req.signal)
    if sig is None:
        return None
    t = np.asarray(sig.t, dtype=float)
    y = values_in(sig, req.signal_unit) if values is None else values
    return operator(req.check).decide(req, t, y, signals, events,
                                      requirement_window(req, start=start, stop=stop), new)


def evaluate_requirement(req: Requirement, signals: dict, events=(), *, start: float,
                         stop: float, step: float, status: str = RunStatus.OK,
                         decided: str | None = None) -> RequirementResult:
    """Run the requirement's operator on ``signals`` (name -> object with ``t``, ``values``,
    ``unit``). ``start``/``stop`` [s] are the run's; a run that ended before the end of the
    window (the robot fell, an FMU failed) fails the requirement with no margin, unless the
    run stopped early with this requirement ``decided`` (the decision its operator took
    there, :data:`~.operators.base.FINAL`, ``UPPER`` or ``LOWER``)."""
    p = req.params
    window = requirement_window(req, start=start, stop=stop)
    t_from, t_until = window["start"], window["stop"]
    sig = signals.get(req.signal)
    if status == RunStatus.TERMINATED and "until" not in p and sig is not None and len(sig.t):
        # a component ended the simulation (fmi2Terminated): the run's end is the data's end,
        # so the default window closes there; an explicit `until` beyond it still fails
        t_until = min(t_until, float(sig.t[-1]))
    base = dict(id=req.id, text=req.text, source=req.source, check=req.check, signal=req.signal,
                reference=req.reference, unit=req.unit, line=req.line)
    if sig is None:
        return RequirementResult(**base, passed=False, margin=None, worst_time=None,
                                 message=f"signal '{req.signal}' is not in the run's data")
    t = np.asarray(sig.t, dtype=float)
    y = _values_in(sig, req.signal_unit)
    window = dict(start=t_from, stop=t_until)
    op = operator(req.check)
    if status == RunStatus.DECIDED and decided is None:
        decided = FINAL if len(t) and t[-1] >= t_until - 0.5 * step else None
    try:
        res = op.evaluate(req, t, y, sig, signals, events, window)
    except Unavailable as exc:
        return RequirementResult(**base, passed=False, margin=None, worst_time=None,
                                 message=str(exc))
    passed, margin = res.passed, req.margin_in_unit(res.margin)
    message = _message(req, res)
    if margin is not None and not np.isfinite(margin):
        # a non-finite sample (the FMU returned NaN/inf) violates every bound by an
        # unmeasurable amount: a failure without a margin
        passed, margin = False, None
        bad = ~np.isfinite(y)
        at = f" at t = {t[np.argmax(bad)]:.4f} s" if bad.any() else ""
        message = f"{req.signal} has a non-finite value{at}"
    t_end = float(t[-1]) if len(t) else start
    if status == RunStatus.DECIDED and decided is not None:
        message = _stopped_early(message, t_end, margin, decided, req)
    elif t_end < t_until - 0.5 * step:
        # the data stop short of the window: the requirement cannot be shown to hold there
        why = f" ({status})" if status and status != RunStatus.OK else ""
        if margin is None and res.details.get("partial_margin") is not None:
            margin = req.margin_in_unit(res.details["partial_margin"])
        if not op.boolean or res.passed:
            before = "" if margin is None else (
                f"; on the data before: margin {margin:+.4g} {req.unit}"
                + ("" if res.worst_time is None else f" at t = {res.worst_time:.3f} s"))
            message = (f"the run ended at t = {t_end:.4f} s{why}, before the end of the window "
                       f"at {t_until:g} s{before}")
            res.details["margin_before_end"] = margin
        # a violation before the stop is a measured failure and keeps its margin; a pass on
        # partial data proves nothing about the rest of the window, so it has none
        passed = False
        if margin is not None and margin >= 0:
            margin = None
    plot = _plot_in_unit(res.plot, req)
    details = {k: (req.margin_in_unit(v) if k in ("max_distance", "distance_at_worst",
                                                  "worst_value") and v is not None else v)
               for k, v in res.details.items()}
    return RequirementResult(**base, passed=bool(passed), margin=margin,
                             worst_time=res.worst_time, message=message, plot=plot,
                             details=details)


def _stopped_early(message: str, t_end: float, margin, decided: str, req) -> str:
    """The message of a requirement decided when its run stopped early."""
    text = f"stopped early at t = {t_end:.4f} s: every verdict decided; {message}"
    if margin is not None and decided in _NOT_FINAL:
        text += (f" (margin {margin:+.4g} {req.unit} on the data up to the stop; "
                 f"{_NOT_FINAL[decided]})")
    return text


def _message(req: Requirement, res) -> str:
    """The operator's finding in the requirement's own unit."""
    if res.margin is None:
        return res.message
    return operator(req.check).message(req, res)


def _plot_in_unit(plot: dict, req: Requirement) -> dict:
    out: dict[str, Any] = {}
    boolean = operator(req.check).boolean
    for key, value in plot.items():
        if key in ("y", "reference", "lower", "upper") and not boolean:
            out[key] = req.value_in_unit(np.asarray(value, dtype=float))
        else:
            out[key] = value
    return out
