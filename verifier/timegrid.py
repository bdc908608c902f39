"""The rules of a run's time grid (communication step and duration), in one place.

Both the scenario parser (:mod:`verifier.scenario`, errors at ``file:line``) and the
master's Python API (:func:`verifier.master.run.simulate`, whose ``step``/``duration``
arguments bypass the parser) check through these functions; each caller passes ``fail``,
which turns ``(key, message)`` into its own :class:`~verifier.errors.InputError` (``key``
is ``"step"`` or ``"duration"``). The module imports nothing of the package, so every
layer may use it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

#: most communication steps a run may have (1e8: 28 h at 1 ms); more is a typo in the
#: duration or step, refused before anything is allocated
MAX_STEPS = 10 ** 8

Fail = Callable[[str, str], Exception]


@dataclass(frozen=True)
class Wording:
    """The messages of the two sign rules: a file's keys are named by the error's field,
    the API's arguments by what they are (the other rules read the same for both)."""

    step: str
    duration: str


#: wording of the scenario file's errors
FILE_WORDING = Wording(step="step must be positive, got {step:g} s",
                       duration="duration must be positive (stop after start), "
                                "got {duration:g} s")
#: wording of ``simulate()``'s argument errors
API_WORDING = Wording(step="the communication step must be positive, got {step:g} s",
                      duration="the stop time must be after the start time (duration "
                               "{duration:g} s)")


def check_positive(step: float, duration: float, fail: Fail,
                   wording: Wording = FILE_WORDING) -> None:
    """Refuse a step or duration [s] that is not positive, or either not finite."""
    if not step > 0:
        raise fail("step", wording.step.format(step=step))
    if not duration > 0:
        raise fail("duration", wording.duration.format(duration=duration))
    if not (math.isfinite(step) and math.isfinite(duration)):
        raise fail("duration", f"step and duration must be finite (step {step:g} s, "
                               f"duration {duration:g} s)")


def check_steps(step: float, duration: float, fail: Fail) -> int:
    """The number of steps of ``step`` [s] in ``duration`` [s] (both positive): at most
    :data:`MAX_STEPS`, and whole to a relative 1e-9 (so 1.0005 s at 1 ms is refused)."""
    n = duration / step
    if n > MAX_STEPS:
        raise fail("duration", f"duration {duration:g} s with step {step:g} s is "
                               f"{n:.3g} steps, more than the {MAX_STEPS:.0e} a run may have")
    if abs(n - round(n)) > 1e-9 * max(1.0, n):
        raise fail("duration", f"duration {duration:g} s is not a whole number of steps of "
                               f"{step:g} s")
    return round(n)


def time_grid(step: float, duration: float, fail: Fail,
              wording: Wording = API_WORDING) -> tuple[float, int]:
    """(step, number of steps) of a run of ``duration`` [s] at ``step`` [s], checked by
    :func:`check_positive` then :func:`check_steps`."""
    check_positive(step, duration, fail, wording)
    return step, check_steps(step, duration, fail)


__all__ = ["MAX_STEPS", "Wording", "FILE_WORDING", "API_WORDING", "check_positive",
           "check_steps", "time_grid"]
