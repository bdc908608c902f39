"""What every check operator shares: the result record, the :class:`CheckOperator` contract,
window and bound helpers on SI arrays, and the unit helpers of the Python API.

An operator is one small module of this package (RTAMT style) holding one
:class:`CheckOperator` subclass: its requirement key, the JSON-schema fragment of its body,
its load-time validation, its evaluation with a margin, the sentence that states a finding
in the requirement's unit, its plot and the functions it adds to the Python API. The
registry (:mod:`verifier.requirements.operators`) lists them; nothing else names them.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from ...units import fmi_unit_to_pint, ureg
from .extrema import range_extrema  # noqa: F401  (re-exported for the operators)

#: tolerance on window edges: sample times are t0 + k*h in floating point
EDGE = 1e-9

#: what :meth:`CheckOperator.decide` says of a requirement on the data of a run so far
#: (None: pending, the run must go on). FINAL: the verdict, the margin and the worst time
#: are those of the full run, however it goes on. UPPER: the verdict is the full run's and
#: the full run's margin is at most the one of the data so far (a violated minimum over
#: time, which can only decrease). LOWER: the verdict is the full run's and its margin is
#: at least the one so far (a satisfied maximum over entry times, which can only increase).
FINAL, UPPER, LOWER = "final", "upper", "lower"


@dataclass
class CheckResult:
    """Outcome of one operator on one run (SI units).

    ``margin`` is ``None`` when no quantity makes sense (a Boolean event) or when the data
    did not cover the window. ``plot`` holds arrays for the report: ``t``, ``y`` and, where
    they apply, ``reference``, ``lower``, ``upper`` (the acceptance tube) and ``abs``.
    """

    passed: bool
    margin: float | None
    worst_time: float | None
    message: str = ""
    plot: dict = field(default_factory=dict)
    details: dict = field(default_factory=dict)


class Unavailable(Exception):
    """An operator cannot run on a run's data (a signal it needs is missing): the
    requirement fails with this message and no margin."""


# --------------------------------------------------------------------------------------
# the contract


#: JSON-schema fragments the operators' bodies are made of
SIGNAL = {"$ref": "#/$defs/signal"}
VALUE = {"$ref": "#/$defs/value"}
QUANTITY = {"$ref": "#/$defs/quantity"}
WINDOW = {"from": QUANTITY, "until": QUANTITY}


class CheckOperator:
    """One temporal operator of the requirement language.

    Subclasses set the class attributes and override what differs from the defaults (a
    bound on a Real signal whose margin is in the signal's unit)."""

    #: the requirement key (``- id: x`` then ``<name>: {...}``)
    name: str = ""
    #: one sentence for the schema, the editor's hover and the docs
    description: str = ""
    #: body keys that are times, converted to seconds at load (besides ``from``/``until``)
    time_keys: tuple[str, ...] = ()
    #: body keys that are values of the signal, converted to its unit at bind
    value_keys: tuple[str, ...] = ()
    #: first of these keys present gives the unit margins are shown in
    display_keys: tuple[str, ...] = ()
    #: the operator takes a Boolean signal and has no margin
    boolean: bool = False
    #: a key of a requirement's list (False: made from another block, e.g. ``baseline:``)
    listed: bool = True

    # -- schema ------------------------------------------------------------------------
    def schema(self) -> dict:
        """JSON-schema fragment of the operator's body (may ``$ref`` :meth:`defs`)."""
        raise NotImplementedError

    def defs(self) -> dict:
        """``$defs`` entries the fragment refers to (shared ones may repeat, equal)."""
        return {}

    # -- loading -----------------------------------------------------------------------
    def validate(self, node, cpath: str, body: dict, params: dict, start: float,
                 stop: float) -> None:
        """Checks of the body beyond the schema and the generic ones, at load (SI times in
        ``params``, the window [start, stop] s). Raise ``node.error(path, msg)``."""

    def check_signal(self, node, req, info) -> None:
        """At bind: the signal's type suits the operator."""
        if info.type == "Boolean":
            boolean = [op.name for op in _registry().values() if op.boolean and op.listed]
            raise node.error(f"{req.path}.signal", f"'{req.signal}' is Boolean: use "
                             + " or ".join(f"'{n}'" for n in boolean))

    # -- evaluation --------------------------------------------------------------------
    def evaluate(self, req, t: np.ndarray, y: np.ndarray, signal, signals: dict, events,
                 window: dict) -> CheckResult:
        """The verdict on one run: ``t`` [s], ``y`` the signal in ``req.signal_unit``,
        ``signal`` the raw signal object, ``signals`` every signal (name -> signal),
        ``events`` the run's :class:`verifier.log.Event` list, ``window`` {start, stop} [s].
        Raise :class:`Unavailable` when the data lack what the operator needs."""
        raise NotImplementedError

    def message(self, req, res: CheckResult) -> str:
        """The finding of ``res`` (which has a margin) stated in the requirement's unit."""
        return res.message

    def decide(self, req, t: np.ndarray, y: np.ndarray, signals: dict, events,
               window: dict, new: int) -> str | None:
        """Early stop: is the outcome of the requirement already decided by the data of a
        run so far? ``t`` [s] and ``y`` (in ``req.signal_unit``) hold every point up to
        now, of which those from index ``new`` arrived since the last call (the points
        before were seen then); ``signals``, ``events`` and ``window`` as for
        :meth:`evaluate`. Returns :data:`FINAL`, :data:`UPPER`, :data:`LOWER` or None
        (pending). A decision must hold whatever the rest of the run brings; the caller
        keeps a decision once taken (asking again only for FINAL), so an operator may look
        at the new points alone for what it has not decided yet. An operator that cannot
        decide early returns None and says why. Every operator overrides it."""
        raise NotImplementedError

    def scale_keys(self, raw: dict) -> list[str] | None:
        """Keys of the body whose values scale the margin (robustness), None: no scale."""
        if "band" in raw:
            return ["band"]
        return [k for k in ("below", "above") if k in raw]

    #: two scale keys (below and above) scale by half the width of the region
    two_sided: bool = True

    # -- report --------------------------------------------------------------------------
    def plot(self, ax, data: dict, result) -> None:
        """Draw the decimated ``data`` (t, y, reference, lower, upper; arrays in the
        requirement's unit) of ``result`` into the matplotlib axes ``ax``: the tolerance
        tube, the reference and the signal. The worst point and the title are drawn by
        the report."""
        td, yd, refd, lod, hid = (data.get(k) for k in ("t", "y", "reference", "lower",
                                                       "upper"))
        name = f"|{result.signal}|" if data.get("abs") else result.signal
        if lod is not None and hid is not None:
            lo_f = np.where(np.isfinite(lod), lod, np.nan)
            hi_f = np.where(np.isfinite(hid), hid, np.nan)
            if np.isfinite(lo_f).any() and np.isfinite(hi_f).any():
                ax.fill_between(td, lo_f, hi_f, color="C2", alpha=0.18, lw=0,
                                label="accepted (tolerance tube)")
            for edge in (lo_f, hi_f):
                if np.isfinite(edge).any():
                    ax.plot(td, edge, color="C2", lw=0.8)
        if refd is not None:
            ax.plot(td, refd, color="C1", lw=1.0, ls="--", label=result.reference)
        ax.plot(td, yd, color="C0", lw=1.0, label=name)
        ax.set_ylabel(f"{name} [{result.unit or ''}]")

    # -- Python API ------------------------------------------------------------------------
    def array_api(self) -> dict[str, Any]:
        """Functions on SI arrays this operator adds to :mod:`verifier.requirements.checks`."""
        return {}

    def unit_api(self) -> dict[str, Any]:
        """Functions with units this operator adds to :mod:`verifier.check`."""
        return {}


def _registry() -> dict:
    from . import OPERATORS
    return OPERATORS


# --------------------------------------------------------------------------------------
# helpers on SI arrays


def window_slice(t: np.ndarray, start: float | None, stop: float | None) -> slice:
    """The samples of increasing times ``t`` in [start, stop] (edges within EDGE), as a
    slice: a view of the arrays, never a copy of them."""
    if start is not None and stop is not None and start > stop + EDGE:
        raise ValueError(f"the window starts at {start:g} s, after its end at {stop:g} s")
    i0 = 0 if start is None else int(np.searchsorted(t, start - EDGE, side="left"))
    i1 = len(t) if stop is None else int(np.searchsorted(t, stop + EDGE, side="right"))
    return slice(i0, max(i0, i1))


def window_closed(t: np.ndarray, window: dict) -> bool:
    """A sample lies after the end of ``window`` ({start, stop} [s]): every sample of the
    window is known (the next sample time is more than EDGE past the end)."""
    return bool(len(t)) and float(t[-1]) > window["stop"] + EDGE


def new_in_window(t: np.ndarray, window: dict, new: int) -> slice:
    """The samples from index ``new`` that lie in ``window``, as a slice of ``t``."""
    w = window_slice(t, window["start"], window["stop"])
    return slice(max(w.start, new), max(w.stop, new))


def window_mask(t: np.ndarray, start: float | None, stop: float | None) -> np.ndarray:
    """The samples of ``t`` (in any order) in [start, stop], as a Boolean mask."""
    if start is not None and stop is not None and start > stop + EDGE:
        raise ValueError(f"the window starts at {start:g} s, after its end at {stop:g} s")
    mask = np.ones(len(t), dtype=bool)
    if start is not None:
        mask &= t >= start - EDGE
    if stop is not None:
        mask &= t <= stop + EDGE
    return mask


def as_arrays(t, y):
    """``t`` and ``y`` as float arrays of one length, ``t`` strictly increasing."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.shape != y.shape or t.ndim != 1:
        raise ValueError(f"time and values must be 1-D arrays of one length, got {t.shape} "
                         f"and {y.shape}")
    if len(t) > 1 and np.any(np.diff(t) <= 0):
        raise ValueError("sample times must be strictly increasing")
    return t, y


def uncovered(t: np.ndarray, start, stop) -> str:
    """Why the samples do not cover the window [start, stop] ("" when they do)."""
    if not len(t):
        return "there are no samples"
    if stop is not None and t[-1] < stop - EDGE:
        return f"the data end at t = {t[-1]:.6g} s, before the window's end at {stop:g} s"
    if start is not None and t[0] > start + EDGE:
        return f"the data begin at t = {t[0]:.6g} s, after the window's start at {start:g} s"
    return ""


def on_partial_data(res: CheckResult, why: str) -> CheckResult:
    """A bound that holds on data not covering the window proves nothing: no verdict of
    pass and no margin (the margin on the data there is kept in ``details``). A violation
    found on them is a measured failure and keeps its margin."""
    if not why:
        return res
    res.details["partial_margin"] = res.margin
    res.message = f"{why}; on the data there: {res.message}"
    if res.passed:
        res.passed, res.margin = False, None
    return res


def empty(name: str, start, stop) -> CheckResult:
    """The failure of ``name`` when no sample lies in the window."""
    return CheckResult(False, None, None,
                       f"{name}: no sample of the signal in the window [{start}, {stop}] s")


def constant(value: float, n: int) -> np.ndarray:
    """A constant plot edge of ``n`` samples: a read-only view of one number (an edge that
    does not move need not cost a copy of the signal)."""
    return np.broadcast_to(np.asarray(value, dtype=float), (n,))


def bound_robustness(y, *, below: float | None = None, above: float | None = None,
                     target: float | None = None, band: float | None = None,
                     absolute: bool = False):
    """Signed distance of each sample to the edge of the allowed region (>= 0 inside).

    The region is ``above <= v <= below`` with v = |y| if ``absolute`` else y, or
    ``|y - target| <= band``. Returns ``(rho, v, lower, upper)`` where lower/upper are the
    region's edges in the units of v (for plots; +/-inf where unbounded).
    """
    y = np.asarray(y, dtype=float)
    if target is not None or band is not None:
        if target is None or band is None:
            raise ValueError("a band needs both 'target' and 'band'")
        v = y
        rho = np.subtract(y, target)
        np.abs(rho, out=rho)
        np.subtract(band, rho, out=rho)
        lower, upper = target - band, target + band
    else:
        if below is None and above is None:
            raise ValueError("a bound needs 'below' and/or 'above'")
        v = np.abs(y) if absolute else y
        rho = np.full(v.shape, np.inf)
        if below is not None:
            np.minimum(rho, below - v, out=rho)
        if above is not None:
            np.minimum(rho, v - above, out=rho)
        lower = -np.inf if above is None else above
        upper = np.inf if below is None else below
    rho[~np.isfinite(v)] = -np.inf   # a NaN sample violates every bound
    return rho, v, lower, upper


BOUND_KEYS = ("below", "above", "target", "band")


def bound_of(params: dict) -> dict:
    """The bound keys of a requirement's SI ``params``."""
    return {k: params[k] for k in BOUND_KEYS if k in params}


def bound_text(req) -> str:
    """``below 110 rpm, above ...`` as the file wrote the bound."""
    return ", ".join(f"{k} {req.raw[k]}" for k in BOUND_KEYS if k in req.raw)


def signal_text(req) -> str:
    """The signal as the requirement bounds it (``|plant.theta|`` with ``abs: true``)."""
    return f"|{req.signal}|" if req.params.get("abs") else req.signal


def bound_properties(extra: dict | None = None) -> dict:
    """The schema properties of a bound body (signal, abs, below, above, target, band),
    ``extra`` keys, then the window."""
    props = {"signal": SIGNAL, "abs": {"type": "boolean"}, "below": VALUE, "above": VALUE,
             "target": VALUE, "band": VALUE}
    props.update(extra or {})
    props.update(WINDOW)
    return props


BOUND_ANY_OF = [{"required": ["below"]}, {"required": ["above"]},
                {"required": ["target", "band"]}]


# --------------------------------------------------------------------------------------
# the Python API with units (verifier.check)


@dataclass
class Result(CheckResult):
    """A :class:`~verifier.requirements.checks.CheckResult` whose ``margin`` (and plot
    arrays) are in ``unit``, the unit of the signal's values."""

    unit: str = ""

    @property
    def margin_quantity(self):
        """The margin as a pint quantity (None when there is none)."""
        if self.margin is None:
            return None
        return ureg.Quantity(self.margin, fmi_unit_to_pint(self.unit) or "dimensionless")


def quantity(value):
    """``value`` as a quantity of our registry, or None for a bare number."""
    if isinstance(value, bool):
        raise TypeError(f"expected a number or a quantity, got {value!r}")
    if isinstance(value, (int, float, np.integer, np.floating)):
        return None
    if isinstance(value, str):
        try:
            q = ureg.Quantity(value.strip())
        except Exception:
            raise ValueError(f"not a quantity: {value!r} (write e.g. '110 rpm')") from None
        return q if hasattr(q, "units") else ureg.Quantity(q)
    if hasattr(value, "magnitude") and hasattr(value, "units"):   # pint, any registry
        return ureg.Quantity(value.magnitude, str(value.units))
    raise TypeError(f"expected a number or a quantity, got {value!r}")


def in_unit(value, unit: str | None, what: str):
    """``value`` in ``unit`` (pint text; None: the values' unit is unknown)."""
    if value is None:
        return None
    q = quantity(value)
    if q is None:
        return float(value)
    if unit is None:
        raise ValueError(f"{what}={value!r} has a unit but the signal's unit is not known: "
                         "pass the Signal, or unit= with arrays")
    target = fmi_unit_to_pint(unit) or "dimensionless"
    try:
        return float(q.to(target).magnitude)
    except Exception:
        raise ValueError(f"{what}={value!r} cannot be expressed in {unit or '1'}, the unit of "
                         "the signal") from None


def seconds(value, what: str):
    """A time given as a quantity or a bare number of seconds, in seconds."""
    return in_unit(value, "s", what)


def signal_arrays(args, unit, name: str):
    """(t, values, unit) from (Signal,) or (t, values)."""
    if len(args) == 1:
        sig = args[0]
        if not hasattr(sig, "t") or not hasattr(sig, "values"):
            raise TypeError(f"{name}() takes a Signal, or t and values")
        return np.asarray(sig.t, float), np.asarray(sig.values), \
            unit if unit is not None else getattr(sig, "unit", "")
    if len(args) == 2:
        return np.asarray(args[0], float), np.asarray(args[1]), unit
    raise TypeError(f"{name}() takes a Signal, or t and values")


def unit_result(res: CheckResult, unit: str | None) -> Result:
    """``res`` with the unit its margin is in."""
    return Result(**{f.name: getattr(res, f.name) for f in fields(CheckResult)},
                  unit=unit or "")


def bounds_in_unit(unit, below, above, target, band):
    """The given bound values in ``unit``."""
    return {k: in_unit(v, unit, k) for k, v in
            (("below", below), ("above", above), ("target", target), ("band", band))
            if v is not None}
