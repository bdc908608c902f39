"""Search LQG design inputs that pass the paper's requirements on Plant and PlantHiFi.

    python scripts/design_search.py [--maxfev 40] [--jobs 1] [--start x_max.0=0.3,...]
                                    [--objective margins|capability]

The design loop of the paper's Fig 20 as a script: Bryson limits (x_max, u_max) and the
Kalman process-noise intensities are varied as log-scale factors of the defaults by
scipy.optimize (Nelder-Mead, derivative free: every evaluation is a set of simulations), and
each candidate runs the nominal scenario of requirements/{sine_tracking, initial_angle,
push_recovery}.yaml on both closed loops (the files in requirements/ and requirements/hifi/).

Objectives (positive means every requirement passes on both plants):

- ``margins``: the smallest requirement margin, each divided by its own scale (tolerance,
  band, limit). When every candidate falls on PlantHiFi this is flat (-1) and gives the
  search nothing to climb.
- ``capability``: the three files must pass on Plant (else the score is -2 plus Plant's
  smallest normalised margin); then the score is min(largest tilt recovered / 30 deg,
  largest push recovered / 4 N) - 1 on PlantHiFi, each found by bisection of the file's
  initial_state.theta and push.force (0.5 deg, 0.1 N), the quantities the paper's searches
  report.

Prints every evaluation and the best design as a design file (requirements/designs/*.yaml).
"""

from __future__ import annotations

import argparse
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

FILES = [f"requirements/{d}{n}.yaml" for d in ("", "hifi/")
         for n in ("sine_tracking", "initial_angle", "push_recovery")]
#: margin scale per requirement id (its own tolerance), in its unit (cm, deg, rpm)
SCALE = {"tracking": 10.0, "tilt-settles": 2.0, "wheel-speed": 110.0}
#: searched inputs: name -> (default, unit text, low, high) of the factor exponent (log10)
DEFAULTS = {
    "x_max.0": (0.01, "m"), "x_max.1": (math.radians(20.0), "rad"),
    "x_max.2": (0.0151, "m/s"), "x_max.3": (2 * math.pi / 60, "rad/s"),
    "u_max": (0.0153, "N*m"),
    "process_noise.1": (1e-4, "rad^2/s"), "process_noise.3": (1.0, "rad^2/s^3"),
}
NAMES = list(DEFAULTS)
PN_DEFAULT = (1e-10, 1e-4, 1e-2, 1.0)
PN_UNITS = ("m^2/s", "rad^2/s", "m^2/s^3", "rad^2/s^3")
X_UNITS = ("m", "rad", "m/s", "rad/s")


def design_mapping(z) -> dict:
    """Design block (quantity texts) for the log10 factors ``z`` of NAMES."""
    val = {n: DEFAULTS[n][0] * 10.0 ** float(zi) for n, zi in zip(NAMES, z)}
    x_max = [val[f"x_max.{i}"] for i in range(4)]
    pn = list(PN_DEFAULT)
    pn[1], pn[3] = val["process_noise.1"], val["process_noise.3"]
    return {"x_max": [f"{x:.6g} {u}" for x, u in zip(x_max, X_UNITS)],
            "u_max": f"{val['u_max']:.6g} N*m",
            "process_noise": [f"{p:.6g} {u}" for p, u in zip(pn, PN_UNITS)]}


def _run_file(args):
    path, design = args
    from verifier.requirements.loader import load_requirement_file
    from verifier.requirements.runs import run_point
    from verifier.requirements.signals import default_catalog

    rf = load_requirement_file(ROOT / path)
    rf = replace(rf, design=design).bind(default_catalog(rf.system))
    out = run_point(rf, "nominal", {}, None, keep_plots=False)
    margins = {}
    for r in out.results:
        if r.margin is None or not math.isfinite(r.margin):
            margins[r.id] = 1.0 if r.passed else -1.0
        else:
            margins[r.id] = r.margin / SCALE.get(r.id, 1.0)
    return path, margins


def evaluate(design: dict, pool) -> tuple[float, dict]:
    results = dict(pool.map(_run_file, [(f, design) for f in FILES]))
    score = min(m for ms in results.values() for m in ms.values())
    return score, results


def _passes(path: str, design: dict, values: dict) -> bool:
    from verifier.requirements.runs import run_point

    out = run_point(_bound(path, design), "probe", values, None, keep_plots=False)
    return all(r.passed for r in out.results)


_BOUND: dict = {}


def _bound(path: str, design: dict):
    from verifier.requirements.loader import load_requirement_file
    from verifier.requirements.signals import default_catalog

    key = (path, repr(design))
    if key not in _BOUND:
        rf = load_requirement_file(ROOT / path)
        _BOUND.clear()
        _BOUND[key] = replace(rf, design=design).bind(default_catalog(rf.system))
    return _BOUND[key]


def largest(path: str, design: dict, parameter: str, unit: str, high: float,
            resolution: float) -> float:
    """Largest value of ``parameter`` in [0, high] at which every requirement of ``path``
    passes, by bisection (0 passes, as the files' sweeps start there)."""
    lo, hi = 0.0, high
    if _passes(path, design, {parameter: f"{high} {unit}"}):
        return high
    while hi - lo > resolution:
        mid = 0.5 * (lo + hi)
        if _passes(path, design, {parameter: f"{mid:.6g} {unit}"}):
            lo = mid
        else:
            hi = mid
    return lo


def _capability(args):
    path, design = args
    if "initial_angle" in path:
        return path, largest(path, design, "initial_state.theta", "deg", 30.0, 0.5) / 30.0
    return path, largest(path, design, "push.force", "N", 4.0, 0.1) / 4.0


def evaluate_capability(design: dict, pool) -> tuple[float, dict]:
    plant_files = [f for f in FILES if "/hifi/" not in f]
    results = dict(pool.map(_run_file, [(f, design) for f in plant_files]))
    plant = min(m for ms in results.values() for m in ms.values())
    if plant <= 0:
        return -2.0 + plant, results
    hifi = [f for f in FILES if "/hifi/" in f and "sine" not in f]
    for path, frac in pool.map(_capability, [(f, design) for f in hifi]):
        results[path] = {"largest/paper": frac}
    return min(r["largest/paper"] for f, r in results.items() if "/hifi/" in f) - 1.0, results


class _InProcess:
    """``--jobs 1``: map in this process (the FMUs and designs stay loaded between runs)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    @staticmethod
    def map(fn, items):
        return [fn(i) for i in items]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--maxfev", type=int, default=40)
    parser.add_argument("--jobs", type=int, default=1,
                        help="worker processes (1: in this process)")
    parser.add_argument("--objective", choices=("margins", "capability"), default="margins")
    parser.add_argument("--start", default="", help="initial log10 factors, e.g. "
                        "x_max.0=0.7,u_max=0.3")
    args = parser.parse_args(argv)
    z0 = np.zeros(len(NAMES))
    for item in filter(None, args.start.split(",")):
        k, _, v = item.partition("=")
        z0[NAMES.index(k.strip())] = float(v)
    best = {"score": -math.inf}
    score_of = evaluate_capability if args.objective == "capability" else evaluate
    with (ProcessPoolExecutor(max_workers=args.jobs) if args.jobs > 1 else _InProcess()) as pool:
        def cost(z):
            design = design_mapping(z)
            score, res = score_of(design, pool)
            worst = min(((f, k, m) for f, ms in res.items() for k, m in ms.items()),
                        key=lambda t: t[2])
            print(f"score {score:+.4f}  z = {np.round(z, 3).tolist()}  worst: {worst[0]} "
                  f"{worst[1]}", flush=True)
            if score > best["score"]:
                best.update(score=score, design=design, results=res, z=z.copy())
            return -score
        minimize(cost, z0, method="Nelder-Mead",
                 options={"maxfev": args.maxfev, "initial_simplex":
                          np.vstack([z0] + [z0 + 0.5 * e for e in np.eye(len(NAMES))])})
    print("\nbest score", best["score"], "z =", np.round(best["z"], 3).tolist())
    print("design:")
    d = best["design"]
    print(f"  x_max: [{', '.join(d['x_max'])}]")
    print(f"  u_max: {d['u_max']}")
    print(f"  process_noise: [{', '.join(d['process_noise'])}]")
    for f, ms in best["results"].items():
        print(f"  {f}: " + ", ".join(f"{k} {m:+.3f}" for k, m in ms.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
