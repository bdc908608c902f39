"""Batch minimisers over the unit cube: CMA-ES (the library ``cma``) and uniform sampling.

Both ask for one batch of points at a time, so that a batch runs as parallel simulations,
and both stop at the first point that satisfies ``stop`` (a violation, for falsification)
or when the budget of evaluations is spent. The last batch is cut to fit the budget.

CMA-ES, from the maintained reference implementation ``cma`` (N. Hansen), because its
ask/tell interface hands out a whole generation at once (one parallel batch of
4 + 3 ln d points), it works on the bounded cube directly (its boundary transformation),
needs no gradient and is invariant to the scaling of the objective, and it can be driven
with our own random generator, so a seed fixes every point without touching NumPy's global
state. When a run of CMA-ES converges before the budget is spent it restarts from a new
random point (a falsifier that has settled on a local minimum above zero has not finished).

Uniform sampling, in batches of the same size, is the baseline a guided search must beat.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

METHODS = ("cma", "random")

#: evaluate(points) -> [(value to minimise, payload)] in the order of ``points``
Evaluate = Callable[[Sequence[np.ndarray]], list[tuple[float, Any]]]


@dataclass
class Trace:
    """Every evaluation of one minimisation, in the order they were asked for."""

    points: list[np.ndarray] = field(default_factory=list)
    values: list[float] = field(default_factory=list)
    payloads: list[Any] = field(default_factory=list)
    stopped_at: int | None = None     #: index of the first point that met ``stop``
    restarts: int = 0

    @property
    def evaluations(self) -> int:
        return len(self.values)

    def best_index(self) -> int:
        """Index of the smallest value (the first if tied)."""
        return int(np.argmin(self.values))

    def running_minimum(self) -> list[float]:
        """The smallest value so far after each evaluation."""
        return np.minimum.accumulate(np.asarray(self.values, float)).tolist()


def default_popsize(dim: int) -> int:
    """CMA-ES's default population, 4 + floor(3 ln d), used by both methods."""
    return 4 + int(3 * math.log(max(dim, 1)))


def minimise(evaluate: Evaluate, dim: int, *, budget: int, seed: int, method: str = "cma",
             x0: Sequence[float] | None = None, sigma0: float = 0.3,
             popsize: int | None = None,
             stop: Callable[[float, Any], bool] | None = None) -> Trace:
    """Minimise over [0, 1]^dim with at most ``budget`` evaluations.

    ``x0``: the first mean of CMA-ES (default: a random point of the cube); ``sigma0``: its
    initial step, in cube units. ``stop(value, payload)`` ends the search after the batch
    holding the first point for which it is true."""
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r} (one of {', '.join(METHODS)})")
    rng = np.random.default_rng(seed)
    lam = popsize or default_popsize(dim)
    trace = Trace()

    def run_batch(points: list[np.ndarray]) -> list[float]:
        points = points[:budget - trace.evaluations]
        results = evaluate(points)
        for x, (value, payload) in zip(points, results):
            trace.points.append(np.asarray(x, float))
            trace.values.append(float(value))
            trace.payloads.append(payload)
            if trace.stopped_at is None and stop is not None and stop(value, payload):
                trace.stopped_at = trace.evaluations - 1
        return [float(v) for v, _ in results]

    def done() -> bool:
        return trace.stopped_at is not None or trace.evaluations >= budget

    if method == "random":
        while not done():
            run_batch(list(rng.random((lam, dim))))
        return trace

    import cma
    start = np.asarray(x0, float) if x0 is not None else rng.random(dim)
    while not done():
        opts = {"bounds": [0.0, 1.0], "popsize": lam, "verbose": -9, "seed": np.nan,
                "randn": lambda *shape: rng.standard_normal(shape),
                "tolfun": 1e-6, "tolx": 1e-4}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            es = cma.CMAEvolutionStrategy(list(start), sigma0, opts)
            while not done() and not es.stop():
                asked = es.ask()
                values = run_batch([np.asarray(x, float) for x in asked])
                if len(values) < len(asked):   # budget spent mid-generation
                    break
                es.tell(asked, values)
        if not done():
            trace.restarts += 1
            start = rng.random(dim)
    return trace
