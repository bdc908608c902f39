"""Design tuning: the design inputs that maximise the smallest normalised margin.

The paper's design loop (Fig 20) by machine: every candidate design re-derives the LQR and
Kalman gains (as a ``design:`` block does) and runs every requirement file in full: nominal
run, sweep points and capability search. The objective is the smallest normalised margin
over all of them (:mod:`verifier.search.robustness`: a requirement's margin over its
tolerance, a search's capability over its required minimum), so a design that buys tracking
margin by spending the 110 rpm margin of the 30 deg recovery is not mistaken for a better
one. CMA-ES (:mod:`verifier.search.optimizers`) searches the varied inputs on a log scale
(Bryson limits and noise intensities are judged by factors), starting from the default
design, which is the first evaluation: the result is never worse than the default.

``--vary`` names a design input, ``design.x_max`` (every entry of a vector),
``design.x_max.0`` (one entry), optionally with bounds, ``design.x_max.0=0.5 cm..2 cm``;
without bounds an input ranges over a factor of :data:`DEFAULT_FACTOR` either way of its
default. ``design.R_v`` is the process-noise intensity (``process_noise``).
"""

from __future__ import annotations

import re
import tempfile
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from ..design.inputs import _KEYS as DESIGN_KEYS
from ..design.inputs import DesignInputs
from ..errors import InputError
from ..names import did_you_mean
from ..units import UnitParseError, parse_quantity
from .optimizers import minimise
from .robustness import FAILED, run_margins, search_margin
from .space import Box, Dimension

#: default range of an input given without bounds: [default / F, default * F]
DEFAULT_FACTOR = 4.0
#: objective of a candidate whose design has no solution (an unstable Riccati solution...)
INFEASIBLE = 10 * FAILED
#: how a design input is written in a design file, per entry
DISPLAY_UNITS = {"x_max": ("cm", "deg", "cm/s", "rpm"), "u_max": "N*m",
                 "placement_pole": "1/s", "period": "ms",
                 "process_noise": ("m^2/s", "rad^2/s", "m^2/s^3", "rad^2/s^3"),
                 "accel_motion_std": "deg"}
ALIASES = {"R_v": "process_noise"}


def _default(key: str):
    return getattr(DesignInputs(), DESIGN_KEYS[key][0])


def _si_units(key: str):
    return DESIGN_KEYS[key][1]


def _to_display(value_si: float, si_unit: str, unit: str) -> float:
    from ..units import ureg
    return float(ureg.Quantity(value_si, si_unit).to(unit).magnitude)


def parse_vary(texts: Sequence[str]) -> Box:
    """``--vary`` options -> a Box of design inputs (each log-scaled, in its display unit)."""
    dims: list[Dimension] = []
    seen = set()
    for text in texts:
        head, _, bounds = text.partition("=")
        head = head.strip()
        m = re.fullmatch(r"design\.([A-Za-z_]+)(?:\.(\d+))?", head)
        if not m:
            raise InputError(f"'{text}': expected design.<input>[.<index>][=LOW..HIGH], e.g. "
                             "design.x_max or 'design.u_max=0.01 N*m..0.05 N*m'", field="--vary")
        key, index = ALIASES.get(m.group(1), m.group(1)), m.group(2)
        if key not in DESIGN_KEYS:
            raise InputError(f"unknown design input '{m.group(1)}'"
                             f"{did_you_mean(m.group(1), list(DESIGN_KEYS) + list(ALIASES))}; "
                             f"known: {', '.join(DESIGN_KEYS)}", field="--vary")
        default, si, shown = _default(key), _si_units(key), DISPLAY_UNITS[key]
        vector = isinstance(si, tuple)
        if index is not None and not vector:
            raise InputError(f"'{key}' is a single value, not a vector", field="--vary")
        if vector and index is not None and int(index) >= len(si):
            raise InputError(f"'{key}' has {len(si)} entries (index 0..{len(si) - 1})",
                             field="--vary")
        entries = ([int(index)] if index is not None else list(range(len(si)))) if vector \
            else [None]
        if bounds and len(entries) > 1:
            raise InputError(f"bounds for a vector input apply to one entry: write "
                             f"design.{key}.<index>=LOW..HIGH", field="--vary")
        for i in entries:
            path = f"design.{key}" + ("" if i is None else f".{i}")
            if path in seen:
                raise InputError(f"'{path}' is varied twice", field="--vary")
            seen.add(path)
            d_si = default[i] if i is not None else default
            u_si = si[i] if i is not None else si
            unit = shown[i] if i is not None else shown
            center = _to_display(d_si, u_si, unit)
            if bounds:
                lo_text, sep, hi_text = bounds.partition("..")
                if not sep:
                    raise InputError(f"'{text}': bounds are LOW..HIGH with units",
                                     field="--vary")
                try:
                    lo = _to_display(parse_quantity(lo_text.strip(), u_si), u_si, unit)
                    hi = _to_display(parse_quantity(hi_text.strip(), u_si), u_si, unit)
                except UnitParseError as exc:
                    raise InputError(f"{path}: {exc}", field="--vary") from None
            else:
                lo, hi = sorted((center / DEFAULT_FACTOR, center * DEFAULT_FACTOR))
            if not (lo > 0 and hi > lo) and not (key == "placement_pole" and hi > lo):
                raise InputError(f"{path}: bounds must be positive with LOW < HIGH, got "
                                 f"{lo:g}..{hi:g} {unit}", field="--vary")
            dims.append(Dimension(path, lo, hi, unit, log=lo > 0))
    if not dims:
        raise InputError("nothing to tune: give --vary design.<input>", field="--vary")
    return Box(tuple(dims))


def design_mapping(box: Box, values: dict[str, float]) -> dict:
    """The design block (quantity texts in display units) of the varied ``values`` (in the
    dimensions' units); the entries of a vector that are not varied keep their default."""
    out: dict = {}
    for path, value in values.items():
        key, _, index = path[len("design."):].partition(".")
        si, shown = _si_units(key), DISPLAY_UNITS[key]
        if isinstance(si, tuple):
            if key not in out:
                out[key] = [f"{_to_display(v, s, u):.6g} {u}"
                            for v, s, u in zip(_default(key), si, shown)]
            out[key][int(index)] = f"{value:.6g} {shown[int(index)]}"
        else:
            out[key] = f"{value:.6g} {shown}"
    return out


def default_point(box: Box) -> np.ndarray:
    """The default design in the unit cube of ``box``."""
    u = []
    for d in box.dimensions:
        key, _, index = d.path[len("design."):].partition(".")
        si, shown = _si_units(key), DISPLAY_UNITS[key]
        if isinstance(si, tuple):
            v = _to_display(_default(key)[int(index)], si[int(index)], shown[int(index)])
        else:
            v = _to_display(_default(key), si, shown)
        u.append(min(1.0, max(0.0, d.unit_coordinate(v))))
    return np.asarray(u)


# --------------------------------------------------------------------------------------
# the objective of one design over the files


def file_margins(outcome) -> dict[str, dict]:
    """``{label: {margin (normalised), value, unit}}`` of a FileOutcome: each requirement of
    the nominal run, the smallest over the sweep points per requirement, the search."""
    rf = outcome.rf
    out: dict[str, dict] = {}
    norm = run_margins(rf, outcome.nominal.results)
    for r in outcome.nominal.results:
        out[r.id] = {"margin": norm[r.id], "value": r.margin, "unit": r.unit}
    for point in outcome.sweep:
        norm = run_margins(rf, point.results)
        for r in point.results:
            label = f"sweep:{r.id}"
            if label not in out or norm[r.id] < out[label]["margin"]:
                out[label] = {"margin": norm[r.id], "value": r.margin, "unit": r.unit,
                              "point": {k: str(v) for k, v in point.values.items()}}
    if outcome.search is not None:
        s = outcome.search
        out[f"search:{s.parameter}"] = {"margin": search_margin(s), "value": s.found,
                                        "unit": s.unit, "minimum": s.minimum}
    return out


@dataclass
class DesignEvaluation:
    design: dict                  #: the design block of the candidate
    objective: float              #: smallest normalised margin over every file
    margins: dict                 #: file -> label -> {margin, value, unit}
    passed: bool
    error: str | None = None

    def to_dict(self) -> dict:
        """The evaluation as a JSON-ready dict."""
        return {"design": self.design, "objective": self.objective, "passed": self.passed,
                "error": self.error, "margins": self.margins}


def evaluate_design(files: list, design: dict, *, jobs: int | None = None, executor=None,
                    progress: Callable[[str], None] | None = None) -> DesignEvaluation:
    """Run every bound requirement file with ``design`` and collect its margins (on
    ``executor``, a :class:`verifier.executor.Executor`; default a new one of ``jobs``)."""
    from ..requirements.runs import run_file
    margins: dict[str, dict] = {}
    passed = True
    saved = [rf.design for rf in files]
    try:
        with tempfile.TemporaryDirectory(prefix="verify-tune-") as tmp:
            for rf in files:
                # the inputs not varied keep the file's own design: block, if any
                rf.design = {**(rf.design or {}), **design}
                outcome = run_file(rf, f"{tmp}/{rf.stem}", jobs=jobs, executor=executor,
                                   progress=progress)
                margins[rf.path] = file_margins(outcome)
                passed = passed and outcome.passed
    except InputError as exc:   # the design equations have no solution for this candidate
        return DesignEvaluation(design, INFEASIBLE, margins, False, error=str(exc))
    finally:
        for rf, d in zip(files, saved):
            rf.design = d
    objective = min((m["margin"] for f in margins.values() for m in f.values()),
                    default=INFEASIBLE)
    return DesignEvaluation(design, float(objective), margins, passed)


# --------------------------------------------------------------------------------------


@dataclass
class TuneResult:
    box: Box
    evaluations: list[DesignEvaluation]
    best: int                     #: index of the best evaluation
    seed: int
    budget: int
    complete: bool = True

    @property
    def before(self) -> DesignEvaluation:
        return self.evaluations[0]

    @property
    def after(self) -> DesignEvaluation:
        return self.evaluations[self.best]

    def to_dict(self) -> dict:
        """The tuning as a JSON-ready dict (tuning.json): settings, before and after, and every
        evaluation numbered from 1."""
        return {"vary": self.box.describe(), "seed": self.seed, "budget": self.budget,
                "complete": self.complete,
                "optimizer": "CMA-ES (cma) on the log-scaled design inputs, from the default",
                "objective": "smallest normalised margin over every requirement, sweep point "
                             "and search of the files",
                "objective_before": self.before.objective,
                "objective_after": self.after.objective,
                "design_before": self.before.design, "design_after": self.after.design,
                "passed_before": self.before.passed, "passed_after": self.after.passed,
                "margins_before": self.before.margins, "margins_after": self.after.margins,
                "best_evaluation": self.best + 1,
                "evaluations": [dict(e.to_dict(), evaluation=i + 1)
                                for i, e in enumerate(self.evaluations)]}


def tune(evaluate: Callable[[dict], DesignEvaluation], box: Box, *, budget: int, seed: int,
         x0: Sequence[float] | None = None, sigma0: float = 0.15,
         say: Callable[[str], None] | None = None,
         checkpoint: Callable[[TuneResult], None] | None = None) -> TuneResult:
    """Maximise ``evaluate(design block).objective`` over ``box``; the first evaluation is
    ``x0`` (default: the default design). Candidates are evaluated one after the other,
    each with its runs in parallel. ``checkpoint`` gets the (incomplete) result after every
    evaluation, so a run that is stopped keeps what it found. Ctrl-C ends the search with
    what was evaluated."""
    start = default_point(box) if x0 is None else np.asarray(x0, float)
    evaluations: list[DesignEvaluation] = []

    def so_far(complete: bool) -> TuneResult:
        best = max(range(len(evaluations)), key=lambda i: (evaluations[i].objective, -i))
        return TuneResult(box, list(evaluations), best, seed, budget, complete)

    def one(u) -> DesignEvaluation:
        design = design_mapping(box, box.values(u))
        ev = evaluate(design)
        evaluations.append(ev)
        if say:
            best = max(e.objective for e in evaluations)
            say(f"tune evaluation {len(evaluations)}/{budget}: objective {ev.objective:+.4g} "
                f"(best {best:+.4g})")
        if checkpoint:
            checkpoint(so_far(False))
        return ev

    complete = True
    try:
        one(start)   # the default design: objective_before
        if budget > 1:
            minimise(lambda pts: [(-one(u).objective, None) for u in pts], box.size,
                     budget=budget - 1, seed=seed, method="cma", x0=start, sigma0=sigma0)
    except KeyboardInterrupt:
        complete = False
        if not evaluations:
            raise
    return so_far(complete)


def write_design_file(path, result: TuneResult, files: list[str], command: str) -> None:
    """DESIGN.yaml (a design file, :mod:`verifier.design.designfile`): the best design's
    ``design:`` block, with a header saying where it comes from."""
    import yaml
    from pathlib import Path
    after, before = result.after, result.before
    lines = [f"# Design inputs tuned by: {command}",
             f"# Smallest normalised margin over {', '.join(files)}:",
             f"# {before.objective:+.4f} (default design) -> {after.objective:+.4f} "
             f"(this design), best of {len(result.evaluations)} evaluations"
             + ("" if result.complete and len(result.evaluations) == result.budget
                else f" (stopped before the budget of {result.budget})")
             + "; every evaluation in tuning.json beside this file.",
             "# Verify with: verify FILES --design THIS_FILE"]
    doc = {"id": Path(path).stem,
           "description": f"Tuned by verify tune: smallest normalised margin "
                          f"{after.objective:+.4f} against {before.objective:+.4f} for the "
                          f"default design over {', '.join(files)}.",
           "design": after.design}
    body = yaml.safe_dump(doc, sort_keys=False, allow_unicode=True, default_flow_style=None,
                          width=88)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text("\n".join(lines) + "\n" + body, encoding="utf-8")

