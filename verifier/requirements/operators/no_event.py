"""``no_event``: a Boolean signal (``plant.fallen``) never becomes true in the window and
no event of its name was recorded. A Boolean has no margin; the worst time is the first
occurrence.

Early stop: an occurrence in the window decides the failure for good (no margin, and later
occurrences come later), the end of the window the pass."""

from __future__ import annotations

import numpy as np

from .base import (EDGE, FINAL, SIGNAL, WINDOW, CheckOperator, CheckResult, empty,
                   new_in_window, seconds, signal_arrays, unit_result, window_closed,
                   window_mask)


def no_event(t, flag, *, events=(), name: str = "fallen", start=None, stop=None) -> CheckResult:
    """A Boolean signal is never true in the window and no event called ``name`` is in
    ``events`` (:class:`verifier.log.Event` records, ``run.events``). No margin (a Boolean
    has none); the worst time is the first occurrence.

Early stop: an occurrence in the window decides the failure for good (no margin, and later
occurrences come later), the end of the window the pass."""
    t = np.asarray(t, dtype=float)
    flag = np.asarray(flag)
    mask = window_mask(t, start, stop)
    if not mask.any():
        return empty("no_event", start, stop)
    tw, fw = t[mask], flag[mask].astype(float) != 0
    times = []
    for e in events:
        te = e.time
        if e.kind == name and te is not None and (start is None or te >= start - EDGE) \
                and (stop is None or te <= stop + EDGE):
            times.append(float(te))
    if fw.any():
        times.append(float(tw[np.argmax(fw)]))
    plot = {"t": tw, "y": fw.astype(float), "lower": np.zeros(tw.shape),
            "upper": np.zeros(tw.shape)}
    if times:
        first = min(times)
        return CheckResult(False, None, first, f"'{name}' at t = {first:.4f} s", plot)
    return CheckResult(True, None, None, f"no '{name}' in the window", plot)


def no_event_with_units(*signal, events=(), name: str | None = None, start=None, stop=None):
    """A Boolean signal (``plant.fallen``) is never true in the window, and no event called
    ``name`` (default ``fallen``) is in ``events`` (``run.events``). ``no_event(signal)``
    or ``no_event(t, flag)``. No margin: a Boolean has none."""
    t, flag, _ = signal_arrays(signal, "", "no_event")
    return unit_result(no_event(t, flag, events=events, name=name or "fallen",
                                start=seconds(start, "start"), stop=seconds(stop, "stop")),
                       "")


class NoEvent(CheckOperator):
    name = "no_event"
    description = ("A Boolean signal (e.g. plant.fallen) is never true and no such event is "
                   "logged.")
    boolean = True

    def schema(self) -> dict:
        return {"description": self.description, "type": "object",
                "additionalProperties": False, "required": ["signal"],
                "properties": {"signal": SIGNAL, **WINDOW}}

    def check_signal(self, node, req, info) -> None:
        if info.type == "Real":
            raise node.error(f"{req.path}.signal", f"{self.name} needs a Boolean signal; "
                             f"'{req.signal}' is Real (use 'never' with a bound)")

    def evaluate(self, req, t, y, signal, signals, events, window) -> CheckResult:
        name = req.signal.rpartition(".")[2]
        return no_event(t, np.asarray(signal.values), events=events, name=name, **window)

    def decide(self, req, t, y, signals, events, window, new):
        """FINAL once the flag was true in the window or an event of its name was recorded
        there (the first occurrence cannot move: later ones come later), or once the window
        has ended; else pending."""
        if window_closed(t, window):
            return FINAL
        name = req.signal.rpartition(".")[2]
        w = new_in_window(t, window, new)
        if np.any(np.asarray(y[w]) != 0):
            return FINAL
        lo, hi = window["start"] - EDGE, window["stop"] + EDGE
        if any(e.kind == name and e.time is not None and lo <= e.time <= hi for e in events):
            return FINAL
        return None

    def scale_keys(self, raw):
        return None

    def plot(self, ax, data, result) -> None:
        ax.step(data["t"], data["y"], where="post", color="C0", label=result.signal)
        ax.set_ylim(-0.1, 1.1)
        ax.set_ylabel(f"{result.signal} (0/1)")

    def array_api(self):
        return {"no_event": no_event}

    def unit_api(self):
        return {"no_event": no_event_with_units}


OPERATOR = NoEvent()
