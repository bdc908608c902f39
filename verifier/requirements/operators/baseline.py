"""``baseline``: a signal of the run matches the same signal of a baseline log within
tolerances (:func:`verifier.compare.compare_signal`). Made from the file's ``baseline:``
block (one requirement ``baseline-<signal>`` per compared signal), not a key of the
requirement list."""

from __future__ import annotations

from pathlib import Path

from .base import QUANTITY, SIGNAL, CheckOperator, CheckResult

#: the baseline log's signals, by path and modification time (one log at a time)
_BASELINES: dict[tuple, dict] = {}


class Baseline(CheckOperator):
    name = "baseline"
    description = ("Compare the nominal run with a baseline log, signal by signal, within "
                   "tolerances (as verify compare); each signal is checked like a "
                   "requirement, id 'baseline-<signal>'.")
    value_keys = ("abs_tol",)
    display_keys = ("abs_tol",)
    listed = False

    def schema(self) -> dict:
        """The top-level ``baseline:`` block."""
        return {"description": self.description, "type": "object",
                "additionalProperties": False, "required": ["log"],
                "properties": {
                    "log": {"type": "string", "minLength": 1,
                            "description": "MCAP log of the baseline run (path relative to "
                                           "this file)."},
                    "signals": {"type": "array", "minItems": 1, "items": SIGNAL,
                                "description": "Default: every Real signal of the baseline."},
                    "abs_tol": {"description": "Absolute tolerance: one quantity for every "
                                               "signal of its dimension, or signal -> quantity.",
                                "oneOf": [QUANTITY, {"type": "object",
                                                     "additionalProperties": QUANTITY}]},
                    "rel_tol": {"type": "number", "minimum": 0,
                                "description": "Relative tolerance, a fraction of |baseline|."},
                    "time_tol": {"$ref": "#/$defs/quantity",
                                 "description": "Time tolerance (lead and lag)."},
                    "source": {"$ref": "#/$defs/source"}}}

    def evaluate(self, req, t, y, signal, signals, events, window) -> CheckResult:
        """The run's signal against the baseline log's, both in the requirement's signal
        unit, on the requirement's window."""
        from ...compare import compare_signal
        from ...log import read_log
        from ...log.data import Signal
        from ..evaluate import values_in

        path = req.params["log"]
        key = (path, Path(path).stat().st_mtime_ns)
        if key not in _BASELINES:
            _BASELINES.clear()
            _BASELINES[key] = read_log(path).signals
        b = _BASELINES[key][req.signal]
        bv = values_in(b, req.signal_unit)
        keep = (t >= window["start"] - 1e-9) & (t <= window["stop"] + 1e-9)
        bkeep = (b.t >= window["start"] - 1e-9) & (b.t <= window["stop"] + 1e-9)
        c = compare_signal(req.signal, Signal(b.t[bkeep], bv[bkeep], req.signal_unit),
                           Signal(t[keep], y[keep], req.signal_unit),
                           abs_tol=req.params.get("abs_tol", 0.0),
                           rel_tol=req.params["rel_tol"], time_tol=req.params["time_tol"])
        plot = {}
        if c.plot:
            plot = {"t": c.plot["t"], "y": c.plot["y"], "reference": c.plot["baseline"],
                    "lower": c.plot["lower"], "upper": c.plot["upper"]}
        return CheckResult(c.passed, c.margin, c.worst_time, c.message, plot,
                           {"max_distance": c.max_difference})

    def decide(self, req, t, y, signals, events, window, new):
        """Never decided early (pending): the comparison (:func:`verifier.compare.compare_signal`)
        aligns the signals within the time tolerance over the whole window and is not
        incremental; and it only applies to the nominal run, which keeps its log and runs to
        its end."""
        return None

    def message(self, req, res) -> str:
        at = "" if res.worst_time is None else f" at t = {res.worst_time:.3f} s"
        dist = req.margin_in_unit(res.details["max_distance"])
        return (f"largest difference to the baseline {dist:.4g} {req.unit}{at}; "
                + res.message.partition("; ")[2] if "; " in res.message else res.message)


OPERATOR = Baseline()
