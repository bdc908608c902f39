"""Benchmark of campaign execution on dask.distributed (a report, not a test).

    python benchmarks/bench_campaign.py [--duration 30] [--samples 8] [--repeat 2]

Runs the same campaign samples (closed loop on the 0.5 m / 15 s sine with varied vehicle
mass and gyro bias, no logs kept, so every configuration does the same work) three ways,
alternating, ``--repeat`` times, and prints medians:

* directly in this process, one after the other (the simulation time alone);
* on an embedded LocalCluster of 1 worker process (one thread);
* on an embedded LocalCluster of 2 worker processes.

Clusters are started and warmed up (each worker loads the file and the FMUs once) before
the clock starts. Printed: samples per second of each, the speed-up of 2 workers over 1
(target >= 1.8 on 2 cores) and the executor's overhead per sample, (1 worker - direct) / N,
as a share of a sample's simulation time (target <= 5 % for 30 s runs).
"""

from __future__ import annotations

import argparse
import logging
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

FILE = """\
id: bench_campaign
title: benchmark campaign
source: benchmark
scenario:
  duration: {duration} s
  step: 1 ms
  seed: 1
  setpoint: {{kind: sine, amplitude: 0.5 m, period: 15 s}}
campaign:
  samples: {samples}
  sampler: sobol
  seed: 3
  vary:
    vehicle.chassis.mass: {{normal: {{std: 5 %}}}}
    vehicle.gyro.bias: {{normal: {{mean: 0 deg/s, std: 0.5 deg/s}}}}
  pass_probability: 0.5
requirements:
  - id: upright
    text: does not fall
    no_event: {{signal: plant.fallen}}
  - id: wheel-speed
    text: 110 rpm
    always: {{signal: plant.gearbox_speed_rpm, abs: true, below: 110 rpm}}
"""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=30.0, help="simulated seconds per sample")
    ap.add_argument("--samples", type=int, default=8)
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args(argv)

    from distributed import Client, LocalCluster

    from verifier.executor import Executor
    from verifier.requirements.loader import load_requirement_file
    from verifier.requirements.runs import resolve_system
    from verifier.requirements.tasks import RunTask
    from verifier.requirements.tasks import run_task as _worker
    from verifier.requirements.signals import default_catalog

    tmp = Path(tempfile.mkdtemp(prefix="bench_campaign_"))
    path = tmp / "bench.yaml"
    path.write_text(FILE.format(duration=f"{args.duration:g}", samples=args.samples))
    rf = load_requirement_file(path)
    rf.bind(default_catalog(rf.system))
    ssp = resolve_system(rf)
    values = rf.campaign.sample_values(args.samples)
    tasks = [RunTask.of(rf, f"sample-{i}", v, file=str(path), keep_plots=False, ssp=ssp)
             for i, v in enumerate(values)]
    warm = [RunTask.of(rf, "warm", values[0], file=str(path), keep_plots=False, ssp=ssp)]

    def direct():
        for t in tasks:
            _worker(t)

    clusters = {}
    for n in (1, 2):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.ERROR)
        ex = Executor(scheduler=cluster.scheduler_address)
        ex.map(_worker, warm * n, batch_size=1)      # every worker loads file and FMUs
        clusters[n] = (cluster, ex)

    def on(n):
        clusters[n][1].map(_worker, tasks)

    _worker(warm[0])
    times = {"direct": [], "1 worker": [], "2 workers": []}
    try:
        for _ in range(args.repeat):
            for name, fn in (("direct", direct), ("1 worker", lambda: on(1)),
                             ("2 workers", lambda: on(2))):
                t0 = time.perf_counter()
                fn()
                times[name].append(time.perf_counter() - t0)
    finally:
        for cluster, ex in clusters.values():
            ex.close()
            cluster.close()
    med = {k: statistics.median(v) for k, v in times.items()}
    n = args.samples
    print(f"campaign benchmark: {n} samples of {args.duration:g} s simulated, "
          f"{args.repeat} alternating repeats, medians (cores: {os.cpu_count()})")
    for k, v in med.items():
        print(f"  {k:10s} {v:8.2f} s wall   {n / v:6.3f} samples/s   "
              f"{v / n:6.3f} s/sample   runs: {', '.join(f'{x:.2f}' for x in times[k])}")
    speedup = med["1 worker"] / med["2 workers"]
    overhead = (med["1 worker"] - med["direct"]) / n
    share = overhead / (med["direct"] / n)
    print(f"  speed-up 2 workers / 1 worker: {speedup:.2f}x (target >= 1.8x)")
    print(f"  executor overhead per sample: {overhead * 1e3:+.1f} ms = {share * 100:+.2f} % of "
          f"a sample's simulation time (target <= 5 % for 30 s runs)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
