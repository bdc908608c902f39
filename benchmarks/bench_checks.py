"""Peak memory and CPU time of the check operators on long signals (a report, not a test).

Campaigns evaluate many long runs side by side, so each check must stay linear in memory with
a small constant. Prints, for 10**5 and 10**6 samples, the peak traced allocation of
`tracks`, `settles` (with a hold) and `always` in MiB and in copies of the signal (8 bytes a
sample), and the median CPU time of three runs. The target is a few copies at most (the
earlier range-min/max sparse tables cost 21.5 copies in `tracks`, 164 MiB at 10**6 samples);
the plot arrays a result returns (reference and tube) are part of the figure.

Then the cost of a requirement in a file (issue 15: 0.13 s each, 5,000 took 12 minutes):
``verify FILE --jobs 1`` on generated files of N = 100 and 1,000 ``always`` bounds on one
5 s run, whole process, CPU time of the child (user + system), median of three alternating
rounds, the package's byte code compiled first. Printed: CPU per file, per requirement, and
the marginal cost of a requirement between the two sizes (the slope: linear scaling shows as
a slope that does not grow with N).

    python benchmarks/bench_checks.py [--no-files]
"""

from __future__ import annotations

import argparse
import compileall
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

from verifier.requirements.checks import always, settles, tracks


def _measure(f):
    tracemalloc.start()
    f()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    cpu = []
    for _ in range(3):
        c = time.process_time()
        f()
        cpu.append(time.process_time() - c)
    return peak, float(np.median(cpu))


ROOT = Path(__file__).resolve().parents[1]
SIZES = (100, 1000)


def requirement_file(n: int) -> str:
    """A file of ``n`` bounds on the gearbox speed over one 5 s sine run."""
    lines = [f"id: many{n}", f"title: {n} requirements on one run", "scenario:",
             "  duration: 5 s", "  step: 1 ms", "  seed: 1",
             "  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}", "requirements:"]
    for i in range(n):
        lines += [f"  - id: r{i}", f"    text: gearbox speed below {100 + i} rpm",
                  "    always: {signal: plant.gearbox_speed_rpm, abs: true, "
                  f"below: {100 + i} rpm}}"]
    return "\n".join(lines) + "\n"


def _child_cpu(cmd: list[str]) -> float:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    cp = subprocess.run(cmd, capture_output=True, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if cp.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)}: exit {cp.returncode}: {cp.stderr.strip()[-300:]}")
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def files(rounds: int = 3) -> None:
    """CPU of ``verify FILE`` for files of :data:`SIZES` requirements (see the docstring)."""
    compileall.compile_dir(str(ROOT / "verifier"), quiet=1)
    work = Path(tempfile.mkdtemp(prefix="bench-reqs-"))
    cmds = {}
    for n in SIZES:
        path = work / f"many{n}.yaml"
        path.write_text(requirement_file(n), encoding="utf-8")
        cmds[n] = [sys.executable, "-m", "verifier.cli", str(path), "--jobs", "1",
                   "--out", str(work / f"out{n}")]
    _child_cpu(cmds[SIZES[0]])   # warm-up: the FMUs' build cache, the page cache
    cpu: dict[int, list[float]] = {n: [] for n in SIZES}
    for _ in range(rounds):
        for n in SIZES:
            cpu[n].append(_child_cpu(cmds[n]))
    med = {n: statistics.median(v) for n, v in cpu.items()}
    print()
    print(f"verify FILE --jobs 1, N requirements on one 5 s run: whole process, CPU time, "
          f"median of {rounds} alternating rounds")
    print(f"{'N':>6} {'CPU s':>8} {'s/requirement':>14}")
    for n in SIZES:
        print(f"{n:>6} {med[n]:>8.2f} {med[n] / n:>14.4f}")
    a, b = SIZES[0], SIZES[-1]
    print(f"marginal cost of a requirement ({a} -> {b}): "
          f"{(med[b] - med[a]) / (b - a) * 1e3:.2f} ms")
    shutil.rmtree(work, ignore_errors=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-files", action="store_true",
                    help="only the operators on long signals, not the requirement files")
    args = ap.parse_args()
    operators()
    if not args.no_files:
        files()


def operators() -> None:
    """Peak memory and CPU of the operators on 10**5 and 10**6 samples."""
    print(f"{'samples':>8} {'check':>8} {'peak MiB':>9} {'copies':>7} {'CPU s':>7}")
    for n in (10 ** 5, 10 ** 6):
        t = np.arange(n) * 1e-3
        y = np.sin(t) * np.exp(-t / 100)
        r = np.sin(t - 0.3)
        cases = {
            "tracks": lambda: tracks(t, y, t, r, tolerance=0.5, lag=1.0),
            "settles": lambda: settles(t, y, target=0, band=0.5, within=t[-1] / 2, hold=5.0),
            "always": lambda: always(t, y, below=2.0),
        }
        for name, f in cases.items():
            peak, cpu = _measure(f)
            print(f"{n:>8} {name:>8} {peak / 2 ** 20:>9.1f} {peak / (8 * n):>7.1f} {cpu:>7.3f}")


if __name__ == "__main__":
    main()
