"""Falsification statistics, ARCH-COMP style: CMA-ES against uniform random sampling.

Problem with a known answer (the toy of tests/test_search_falsify.py, evaluated in closed
form so that hundreds of trials take seconds): y(t) = b + a t on t in [0, 1 s] with
a, b in [-1, 1]; the requirement |y| < BOUND is violated only near the corners (1, 1) and
(-1, -1), in a fraction (2 - BOUND)^2 / 4 of the box. For each bound, K trials of each method
with the ARCH budget of 300 simulations print the falsification rate and the mean and
median simulations of the falsified trials (and over all trials, an unfalsified one
counting its budget). Figures only; nothing is asserted.

    python benchmarks/bench_falsify.py [--trials 50] [--budget 300]
"""

from __future__ import annotations

import argparse
import time

from verifier.search.batch import PointResult
from verifier.search.falsify import FalsifySpec, falsify
from verifier.search.space import Box, Dimension


def evaluator(bound: float):
    def for_trial(method, trial):
        def evaluate(points):
            out = []
            for p in points:
                a, b = (float(p[k].split()[0]) for k in ("a", "b"))
                margin = bound - max(abs(b), abs(b + a))
                out.append(PointResult(values=p, passed=margin >= 0,
                                       margins={"bounded": margin / bound}))
            return out
        return evaluate
    return for_trial


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=50)
    ap.add_argument("--budget", type=int, default=300)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    box = Box((Dimension("a", -1.0, 1.0, "m"), Dimension("b", -1.0, 1.0, "m")))
    print(f"falsification benchmark: {args.trials} trials per method, budget {args.budget}")
    print(f"{'bound':>6} {'violating':>9} {'method':>7} {'rate':>6} {'mean':>7} {'median':>7} "
          f"{'mean all':>8} {'time':>6}")
    for bound in (1.8, 1.9, 1.95):
        spec = FalsifySpec(box=box, requirements=None, budget=args.budget, trials=args.trials,
                           seed=args.seed)
        share = (2 - bound) ** 2 / 4
        for method in ("cma", "random"):
            t0 = time.process_time()
            s = falsify(evaluator(bound), spec, method=method).statistics()
            dt = time.process_time() - t0
            mean = "—" if s["mean_simulations"] is None else f"{s['mean_simulations']:.1f}"
            med = "—" if s["median_simulations"] is None else f"{s['median_simulations']:g}"
            print(f"{bound:6.2f} {share:9.2%} {method:>7} {s['rate']:6.0%} {mean:>7} {med:>7} "
                  f"{s['mean_simulations_all_trials']:8.1f} {dt:5.1f}s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
