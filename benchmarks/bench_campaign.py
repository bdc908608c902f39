"""Benchmark of campaign execution on dask.distributed (a report, not a test).

    python benchmarks/bench_campaign.py [--duration 30] [--samples 8] [--repeat 5]

Runs the same campaign samples (closed loop on the 0.5 m / 15 s sine with varied vehicle
mass and gyro bias, no logs, so every configuration does the same work) three ways, in
``--repeat`` alternating rounds, and prints medians:

* directly in this process, one after the other (the samples' own cost);
* on the executor's embedded cluster (:func:`verifier.executor.local_cluster`) of 1 worker;
* on the same kind of cluster of 2 workers.

Both clusters are started and warmed up (each worker loads the file and the FMUs once)
before the first round. Measures:

* CPU time [s], user + system: of this process for the direct runs; of this process (client,
  scheduler, nannies) plus the worker processes for a cluster, so the executor's own work is
  counted wherever it runs. The executor's overhead per sample is (1 worker - direct) / N in
  CPU time, as a share of the direct CPU time of a sample (target <= 5 % for 30 s runs);
* wall time for samples per second and the speed-up of 2 workers over 1 (target >= 1.8x on
  2 cores): a parallel speed-up is a wall-time figure. Other jobs on the machine lower it;
  the load average is printed with it.

It also prints where a direct sample's CPU goes: the master's stepping loop (with the
recorder's chunk copies), the rest of ``simulate()`` (reading the SSP, loading and
instantiating the FMUs, parameters, initialization), and the sample's other work
(scenario and vehicle of the sample, requirement evaluation).
"""

from __future__ import annotations

import argparse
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


def _cpu(procs) -> float:
    """User + system CPU seconds of the processes (psutil; a distributed dependency)."""
    return sum(sum(p.cpu_times()[:2]) for p in procs)


def breakdown(rf, tasks) -> dict[str, float]:
    """Median CPU seconds per direct sample: loop, rest of simulate(), rest of the sample."""
    from verifier.requirements.single_run import simulate_scenario
    from verifier.requirements.tasks import run_task
    loop, sim, whole = [], [], []
    for t in tasks:       # each sample once first: both sides then find the same caches
        run_task(t)
    for t in tasks:
        models = {k: v for k, v in t.values.items() if k.startswith(("vehicle.", "design."))}
        fields = {k: v for k, v in t.values.items() if k not in models}
        scenario = rf.scenario_with(fields) if fields else rf.scenario
        c0 = time.process_time()
        run = simulate_scenario(rf, scenario, None, t.ssp, varied=models)
        sim.append(time.process_time() - c0)
        loop.append(run.loop_cpu)
        c0 = time.process_time()
        run_task(t)
        whole.append(time.process_time() - c0)
    return {"loop": statistics.median(loop), "simulate": statistics.median(sim),
            "sample": statistics.median(whole)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=30.0, help="simulated seconds per sample")
    ap.add_argument("--samples", type=int, default=8)
    ap.add_argument("--repeat", type=int, default=5, help="alternating rounds (median)")
    args = ap.parse_args(argv)

    import psutil

    from verifier.executor import Executor, local_cluster
    from verifier.requirements.loader import load_requirement_file
    from verifier.requirements.runs import resolve_system
    from verifier.requirements.signals import default_catalog
    from verifier.requirements.tasks import RunTask
    from verifier.requirements.tasks import run_task as _worker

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
    me = psutil.Process()

    clusters = {}
    for n in (1, 2):
        cluster = local_cluster(n)
        ex = Executor(scheduler=cluster.scheduler_address)
        ex.map(_worker, warm * n, batch_size=1)      # every worker loads file and FMUs
        pids = ex.client().run(os.getpid).values()
        clusters[n] = (cluster, ex, [me] + [psutil.Process(p) for p in pids])

    def direct():
        for t in tasks:
            _worker(t)

    runs = {"direct": (direct, [me])}
    for n, (cluster, ex, procs) in clusters.items():
        runs[f"{n} worker{'s' if n > 1 else ''}"] = (
            lambda ex=ex: ex.map(_worker, tasks), procs)

    _worker(warm[0])
    cpu = {k: [] for k in runs}
    wall = {k: [] for k in runs}
    loads = []
    try:
        split = breakdown(rf, tasks)
        for _ in range(args.repeat):
            for name, (fn, procs) in runs.items():
                c0, t0 = _cpu(procs), time.perf_counter()
                fn()
                wall[name].append(time.perf_counter() - t0)
                cpu[name].append(_cpu(procs) - c0)
            loads.append(os.getloadavg()[0])
    finally:
        for cluster, ex, _ in clusters.values():
            ex.close()
            cluster.close()
    n = args.samples
    mc = {k: statistics.median(v) for k, v in cpu.items()}
    mw = {k: statistics.median(v) for k, v in wall.items()}
    print(f"campaign benchmark: {n} samples of {args.duration:g} s simulated, "
          f"{args.repeat} alternating rounds, medians (cores: {os.cpu_count()}, load average "
          f"during the rounds {min(loads):.1f}-{max(loads):.1f})")
    print(f"  {'':10s} {'CPU s':>7s} {'CPU/sample':>11s} {'wall s':>7s} {'samples/s':>10s}"
          f"   CPU of each round")
    for k in runs:
        print(f"  {k:10s} {mc[k]:7.3f} {mc[k] / n * 1e3:8.1f} ms {mw[k]:7.3f} "
              f"{n / mw[k]:10.2f}   {', '.join(f'{x:.2f}' for x in cpu[k])}")
    print(f"  a direct sample: {split['sample'] * 1e3:.1f} ms CPU = stepping loop "
          f"{split['loop'] * 1e3:.1f} ms + rest of simulate() "
          f"{(split['simulate'] - split['loop']) * 1e3:.1f} ms + the sample's other work "
          f"{(split['sample'] - split['simulate']) * 1e3:.1f} ms")
    speedup = mw["1 worker"] / mw["2 workers"]
    overhead = (mc["1 worker"] - mc["direct"]) / n
    share = overhead / (mc["direct"] / n)
    print(f"  speed-up 2 workers / 1 worker (samples per second, wall): {speedup:.2f}x "
          f"(target >= 1.8x)")
    print(f"  executor overhead per sample (CPU, 1 worker - direct): {overhead * 1e3:+.1f} ms "
          f"= {share * 100:+.1f} % of a sample's CPU time (target <= 5 % for 30 s runs)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
