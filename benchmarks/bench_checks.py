"""Peak memory and CPU time of the check operators on long signals (a report, not a test).

Campaigns evaluate many long runs side by side, so each check must stay linear in memory with
a small constant. Prints, for 10**5 and 10**6 samples, the peak traced allocation of
`tracks`, `settles` (with a hold) and `always` in MiB and in copies of the signal (8 bytes a
sample), and the median CPU time of three runs. The target is a few copies at most (the
earlier range-min/max sparse tables cost 21.5 copies in `tracks`, 164 MiB at 10**6 samples);
the plot arrays a result returns (reference and tube) are part of the figure.

    python benchmarks/bench_checks.py
"""

from __future__ import annotations

import time
import tracemalloc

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


def main() -> None:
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
