"""Falsification: search a box of scenario inputs for a run that violates a requirement.

The practice of the ARCH-COMP falsification category: each trial is an independent search
with its own seed and a budget of simulations (300 there); it stops at its first violation.
Over K trials the statistics are the falsification rate and the mean and median number of
simulations the falsified trials needed. The search minimises the robustness of a run, the
smallest of its requirements' margins normalised by their tolerances
(:mod:`verifier.search.robustness`), with CMA-ES; uniform random sampling with the same
budget and batch size is the baseline.

A trial that spends its budget without a violation has not shown that none exists: it is
reported as "not falsified within N simulations", never as a proof.

The ``falsify:`` block of a requirement file::

    falsify:
      vary:                      # bounded inputs with units: any path that sweep accepts
        push.force: [0 N, 6 N]
        push.time: [2 s, 28 s]
      requirements: [wheel-speed, upright]   # default: all of the file
      budget: 300                # simulations per trial
      trials: 1
      seed: 0
      method: cma                # or random
"""

from __future__ import annotations

import statistics
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ..errors import InputError
from .batch import BatchEvaluator, PointResult
from .optimizers import METHODS, Trace, default_popsize, minimise
from .space import Box, Dimension

#: ARCH-COMP's budget of simulations per trial
DEFAULT_BUDGET = 300


@dataclass
class FalsifySpec:
    box: Box
    requirements: list[str] | None
    budget: int = DEFAULT_BUDGET
    trials: int = 1
    seed: int = 0
    method: str = "cma"
    line: int | None = None


def parse_falsify(node, block: dict, scenario, ids: list[str]) -> FalsifySpec:
    """The ``falsify:`` block (already checked against the JSON Schema): every bound with a
    unit of the right dimension, low below high, known requirement ids; errors at file:line."""
    from ..requirements.loader import Quantity, display_unit, parameter_unit, scenario_with
    from ..requirements.sweep import requirement_subset
    dims = []
    for key, bounds in block["vary"].items():
        path = f"falsify.vary.{key}"
        si = parameter_unit(node, path, key, scenario)
        if si is None:
            raise node.error(path, "the seed is not a continuous input: vary it with a sweep")
        qs = [Quantity(b, f"{path}.{j}", node) for j, b in enumerate(bounds)]
        for q in qs:
            q.check_quantity()
        unit = display_unit(bounds[0])
        if si:   # the path's own unit: a bound of another dimension is an error here
            for q in qs:
                q.to(si, f"'{key}' [{si}]")
        low, high = (q.to(unit if unit != "1" else "", f"'{key}' [{unit}]") for q in qs)
        if not high > low:
            raise node.error(f"{path}.1", f"upper bound {bounds[1]} is not above the lower "
                             f"bound {bounds[0]}")
        dims.append(Dimension(key, low, high, "" if unit == "1" else unit))
    box = Box(tuple(dims))
    for corner in (0.0, 1.0):   # every trial value must parse in the scenario
        scenario_with(node, box.point([corner] * box.size))
    subset = requirement_subset(node, "falsify", block, ids)
    return FalsifySpec(box=box, requirements=subset, budget=block.get("budget", DEFAULT_BUDGET),
                       trials=block.get("trials", 1), seed=block.get("seed", 0),
                       method=block.get("method", "cma"), line=node.line("falsify"))


# --------------------------------------------------------------------------------------


@dataclass
class TrialResult:
    index: int
    seed: int
    falsified: bool
    simulations: int                  #: to the first violation, or the budget
    evaluations: list[dict]           #: every simulation: parameters, robustness, margins
    best: dict                        #: the lowest-robustness evaluation
    restarts: int = 0

    def to_dict(self) -> dict:
        """The trial as a JSON-ready dict (trial numbered from 1)."""
        return {"trial": self.index + 1, "seed": self.seed, "falsified": self.falsified,
                "simulations": self.simulations, "restarts": self.restarts,
                "best": self.best, "evaluations": self.evaluations}


@dataclass
class Campaign:
    """Falsification over K trials with one method."""

    method: str
    budget: int
    trials: list[TrialResult]
    box: Box
    requirements: list[str] | None
    seed: int
    complete: bool = True             #: False when interrupted (the finished trials stay)

    @property
    def falsified(self) -> int:
        return sum(t.falsified for t in self.trials)

    @property
    def best(self) -> dict | None:
        if not self.trials:
            return None
        return min((t.best for t in self.trials), key=lambda b: b["robustness"])

    def statistics(self) -> dict:
        """ARCH-COMP style: rate, mean and median simulations of the falsified trials."""
        sims = [t.simulations for t in self.trials if t.falsified]
        n = len(self.trials)
        return {"trials": n, "falsified": len(sims),
                "rate": (len(sims) / n) if n else None,
                "mean_simulations": statistics.fmean(sims) if sims else None,
                "median_simulations": statistics.median(sims) if sims else None,
                # every trial, an unfalsified one counting its whole budget: a lower bound
                # on the cost of a method that fails to falsify
                "mean_simulations_all_trials": (statistics.fmean(
                    t.simulations for t in self.trials) if n else None)}

    def verdict(self) -> str:
        """One line: falsified in how many trials, or not within the budget."""
        if self.falsified:
            return (f"falsified in {self.falsified} of {len(self.trials)} trials "
                    f"(counterexample: robustness {self.best['robustness']:+.4g})")
        return (f"not falsified within {self.budget} simulations per trial "
                f"({len(self.trials)} trials)")

    def to_dict(self) -> dict:
        """The campaign as a JSON-ready dict: settings, statistics, verdict and trials."""
        stats = self.statistics()
        return {"method": self.method,
                "optimizer": OPTIMIZER_NAMES[self.method],
                "budget": self.budget, "seed": self.seed, "complete": self.complete,
                "vary": self.box.describe(),
                "requirements": self.requirements,
                "trials": stats["trials"], "falsified": stats["falsified"],
                "rate": stats["rate"],
                "simulations": [t.simulations for t in self.trials],
                "mean_simulations": stats["mean_simulations"],
                "median_simulations": stats["median_simulations"],
                "mean_simulations_all_trials": stats["mean_simulations_all_trials"],
                "verdict": self.verdict(),
                "best": self.best,
                "per_trial": [t.to_dict() for t in self.trials]}


OPTIMIZER_NAMES = {"cma": "CMA-ES (cma) on the normalised robustness",
                   "random": "uniform random sampling"}


def trial_seeds(seed: int, trials: int) -> list[int]:
    """Independent seeds per trial from one seed (NumPy's SeedSequence)."""
    return [int(s.generate_state(1)[0]) for s in np.random.SeedSequence(seed).spawn(trials)]


def _evaluation(index: int, box: Box, u, result: PointResult) -> dict:
    return {"simulation": index + 1, "parameters": result.values,
            "values": box.values(u), "robustness": result.robustness,
            "passed": result.passed, "failed": result.failed, "status": result.status,
            "margins": result.margins, "margins_in_unit": result.raw_margins,
            "units": result.units}


def run_trial(evaluator: BatchEvaluator, box: Box, *, budget: int, seed: int,
              method: str = "cma", index: int = 0, popsize: int | None = None) -> TrialResult:
    """One trial: minimise the robustness until the first violation or the budget."""
    def evaluate(points):
        results = evaluator([box.point(u) for u in points])
        return [(r.robustness, r) for r in results]

    trace: Trace = minimise(evaluate, box.size, budget=budget, seed=seed, method=method,
                            popsize=popsize or default_popsize(box.size),
                            stop=lambda value, r: not r.passed)
    n = trace.evaluations if trace.stopped_at is None else trace.stopped_at + 1
    evals = [_evaluation(i, box, u, r) for i, (u, r) in
             enumerate(zip(trace.points[:n], trace.payloads[:n]))]
    if trace.stopped_at is not None:
        best = evals[trace.stopped_at]
    else:
        best = min(evals, key=lambda e: e["robustness"])
    best = dict(best, trial=index + 1)
    return TrialResult(index=index, seed=seed, falsified=trace.stopped_at is not None,
                       simulations=n, evaluations=evals, best=best, restarts=trace.restarts)


def falsify(evaluator_for: Callable[[str, int], BatchEvaluator], spec: FalsifySpec, *,
            method: str | None = None, budget: int | None = None, trials: int | None = None,
            seed: int | None = None, say: Callable[[str], None] | None = None) -> Campaign:
    """K trials of one method. ``evaluator_for(method, trial)`` gives each trial its batch
    evaluator (their own log names). Ctrl-C keeps the finished trials: the campaign comes
    back with ``complete = False``."""
    method = method or spec.method
    if method not in METHODS:
        raise InputError(f"unknown method '{method}' (one of {', '.join(METHODS)})",
                         field="--method")
    budget = budget or spec.budget
    trials = trials or spec.trials
    seed = spec.seed if seed is None else seed
    seeds = trial_seeds(seed, trials)
    camp = Campaign(method=method, budget=budget, trials=[], box=spec.box,
                    requirements=spec.requirements, seed=seed)
    try:
        for k, s in enumerate(seeds):
            t = run_trial(evaluator_for(method, k), spec.box, budget=budget, seed=s,
                          method=method, index=k)
            camp.trials.append(t)
            if say:
                what = (f"falsified at simulation {t.simulations}" if t.falsified else
                        f"not falsified within {budget} simulations")
                say(f"{method} trial {k + 1}/{trials}: {what} "
                    f"(lowest robustness {t.best['robustness']:+.4g})")
    except KeyboardInterrupt:
        camp.complete = False
    return camp
