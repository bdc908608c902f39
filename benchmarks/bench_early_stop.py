"""What the early stop of evaluated-only runs saves (a report, not a test).

    python benchmarks/bench_early_stop.py [--samples 16] [--repeat 3]

Runs the same searches and campaign samples without logs (``--keep-logs none``, so the runs
are only evaluated) with ``early_stop`` off, ``final`` (the default) and ``verdicts``, in
``--repeat`` alternating rounds, in this process (one job: CPU time of this process is the
runs' whole cost), and prints medians of the CPU time with the simulated time the runs
covered and how many stopped early:

* ``initial_angle search``: the capability search of ``requirements/initial_angle.yaml``
  (0 deg .. 60 deg at 0.5 deg); its failing runs are falls, which the closed loop's own
  ``fallen`` stop already ends, and its ``no_event`` covers the whole run: nothing is left
  to save;
* ``robustness_push campaign``: the first ``--samples`` samples of
  ``requirements/robustness_push.yaml`` (30 s sine runs with pushes);
* ``tight-bound search``: the initial_angle scenario and search against a wheel-speed bound
  of 60 rpm and a tilt bound on the first 2 s (``until: 2 s``): failures that are not falls,
  the case early stop is for. Its wheel-speed margins are not final when violated, so only
  ``verdicts`` stops those runs.

Figures are CPU seconds of one whole search or campaign, medians over the rounds.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

TIGHT = """\
id: tight_bound_search
title: initial tilt against a tight wheel-speed bound
source: benchmark
scenario:
  duration: 10 s
  step: 1 ms
  seed: 1
  initial_state: {x_t: 0 m, theta: 30 deg, x_t_dot: 0 m/s, theta_dot: 0 deg/s}
  setpoint: {kind: constant, value: 0 m}
search:
  parameter: initial_state.theta
  from: 0 deg
  to: 30 deg
  resolution: 0.5 deg
  minimum: 20 deg
requirements:
  - id: tilt-early
    text: tilt within 40 deg during the first 2 s
    never: {signal: plant.theta, abs: true, above: 40 deg, until: 2 s}
  - id: wheel-speed
    text: gearbox output below 60 rpm
    always: {signal: plant.gearbox_speed_rpm, abs: true, below: 60 rpm}
"""

MODES = ("off", "final", "verdicts")


def _bound(path: Path, mode: str):
    from verifier.requirements.loader import load_requirement_file
    from verifier.requirements.signals import catalog_for
    rf = load_requirement_file(path)
    rf.early_stop = mode
    return rf.bind(catalog_for(rf))


def _search(path: Path, mode: str, ex, tmp: Path):
    from verifier.requirements.capability import run_search
    rf = _bound(path, mode)
    out = run_search(rf, tmp, executor=ex, keep_logs="none")
    return [(e["status"], e["end_time"]) for e in out.evaluations], out.found


def _campaign(path: Path, mode: str, ex, tmp: Path, samples: int):
    from verifier.requirements.campaign_run import run_campaign
    rf = _bound(path, mode)
    out = run_campaign(rf, tmp, executor=ex, keep_logs="none", samples=samples)
    return [(o.status, o.end_time) for o in out.outcomes], out.passed_count


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=16)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    from verifier.executor import Executor
    from verifier.requirements.single_run import resolve_system

    tmp = Path(tempfile.mkdtemp(prefix="bench-early-stop-"))
    tight = tmp / "tight_bound_search.yaml"
    tight.write_text(TIGHT)
    cases = {
        "initial_angle search": lambda m, ex: _search(ROOT / "requirements/initial_angle.yaml",
                                                      m, ex, tmp),
        "robustness_push campaign": lambda m, ex: _campaign(
            ROOT / "requirements/robustness_push.yaml", m, ex, tmp, args.samples),
        "tight-bound search": lambda m, ex: _search(tight, m, ex, tmp),
    }
    resolve_system(_bound(tight, "off"))   # the default system built before timing
    print(f"{'case':<26} {'mode':<9} {'runs':>5} {'stopped':>8} {'sim s':>8} {'CPU s':>7} "
          f"{'vs off':>7}  result")
    with Executor(jobs=1) as ex:
        for name, case in cases.items():
            case("off", ex)   # warm-up: FMUs loaded, caches filled
            cpu = {m: [] for m in MODES}
            seen = {}
            for _ in range(args.repeat):
                for mode in MODES:   # alternating, so load drifts hit every mode alike
                    c = time.process_time()
                    runs, result = case(mode, ex)
                    cpu[mode].append(time.process_time() - c)
                    seen[mode] = (runs, result)
            base = statistics.median(cpu["off"])
            for mode in MODES:
                runs, result = seen[mode]
                stopped = sum(1 for s, _ in runs if s == "decided")
                sim = sum(e or 0.0 for _, e in runs)
                med = statistics.median(cpu[mode])
                print(f"{name:<26} {mode:<9} {len(runs):>5} {stopped:>8} {sim:>8.1f} "
                      f"{med:>7.2f} {med / base:>6.2f}x  {result}")


if __name__ == "__main__":
    main()
