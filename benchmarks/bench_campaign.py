"""Benchmark of campaign execution on dask.distributed (a report, not a test).

    python benchmarks/bench_campaign.py [--duration 30] [--samples 8] [--repeat 5]

Runs the same campaign samples (closed loop on the 0.5 m / 15 s sine with varied vehicle
mass and gyro bias, no logs, so every configuration does the same work) three ways, in
``--repeat`` rounds whose order alternates (direct, 1, 2 workers; then 2, 1, direct; ...),
and prints medians:

* ``direct``: in this process, one after the other, as ``verify --jobs 1`` runs them;
* ``1 worker``: on the executor's embedded cluster (:func:`verifier.executor.local_cluster`)
  of 1 worker process;
* ``2 workers``: on the same kind of cluster of 2 worker processes.

Each configuration starts from the same steady state: this process and every worker have
run one sample before the timed round (file parsed and bound, FMUs built and loaded). A
cluster is started for its round and closed after it (start-up and warm-up not timed), so
only one cluster is ever alive and no idle cluster's ticks are counted against another.
Measures, each over the same ``--samples`` samples:

* wall time [s] of the whole batch (``Executor.map`` returning, or the direct loop ending),
  the same clock on every side: samples per second, and the speed-up of 2 workers over 1
  (target >= 1.8x on 2 cores; other jobs on the machine lower it, so the load average is
  printed with it);
* CPU time [s], user + system: of this process for ``direct``; of this process (client,
  scheduler, nannies) plus the worker processes for a cluster, so the executor's own work is
  counted wherever it runs. The executor's overhead per sample is (1 worker - direct) / N in
  CPU time, as a share of the direct CPU time of a sample (target <= 5 % for 30 s runs).

It also prints where a direct sample's CPU goes: the master's stepping loop (with the
recorder's chunk copies), the rest of ``simulate()`` (reading the SSP, loading or resetting
the FMUs, parameters, initialization), and the sample's other work (scenario and vehicle of
the sample, requirement evaluation).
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

CONFIGS = ("direct", "1 worker", "2 workers")


def _cpu(procs) -> float:
    """User + system CPU seconds of the processes (psutil; a distributed dependency)."""
    return sum(sum(p.cpu_times()[:2]) for p in procs)


def breakdown(rf, tasks) -> dict[str, float]:
    """Median CPU seconds per direct sample: loop, rest of simulate(), rest of the sample."""
    from verifier.requirements.single_run import simulate_scenario
    from verifier.requirements.tasks import run_task
    loop, sim, whole = [], [], []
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


def timed_round(name, tasks, warm, me) -> tuple[float, float]:
    """(wall s, CPU s) of one round of configuration ``name`` over ``tasks``."""
    import psutil

    from verifier.executor import Executor, local_cluster
    from verifier.requirements.tasks import run_task
    if name == "direct":
        c0, t0 = _cpu([me]), time.perf_counter()
        for t in tasks:
            run_task(t)
        return time.perf_counter() - t0, _cpu([me]) - c0
    n = int(name.split()[0])
    cluster = local_cluster(n)
    ex = Executor(scheduler=cluster.scheduler_address)
    try:
        ex.map(run_task, [warm] * n, batch_size=1)      # every worker loads file and FMUs
        pids = ex.client().run(os.getpid).values()
        procs = [me] + [psutil.Process(p) for p in pids]
        time.sleep(0.2)            # let the start-up's last messages settle
        c0, t0 = _cpu(procs), time.perf_counter()
        ex.map(run_task, tasks)
        wall = time.perf_counter() - t0
        return wall, _cpu(procs) - c0
    finally:
        ex.close()
        cluster.close()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=30.0, help="simulated seconds per sample")
    ap.add_argument("--samples", type=int, default=8)
    ap.add_argument("--repeat", type=int, default=5, help="alternating rounds (median)")
    args = ap.parse_args(argv)

    import psutil

    from verifier.requirements.loader import load_requirement_file
    from verifier.requirements.runs import resolve_system
    from verifier.requirements.signals import default_catalog
    from verifier.requirements.tasks import RunTask, run_task

    tmp = Path(tempfile.mkdtemp(prefix="bench_campaign_"))
    path = tmp / "bench.yaml"
    path.write_text(FILE.format(duration=f"{args.duration:g}", samples=args.samples))
    rf = load_requirement_file(path)
    rf.bind(default_catalog(rf.system))
    ssp = resolve_system(rf)
    values = rf.campaign.sample_values(args.samples)
    tasks = [RunTask.of(rf, f"sample-{i}", v, file=str(path), keep_plots=False, ssp=ssp)
             for i, v in enumerate(values)]
    warm = RunTask.of(rf, "warm", values[0], file=str(path), keep_plots=False, ssp=ssp)
    me = psutil.Process()
    run_task(warm)       # this process too: file bound, FMUs loaded, as each worker

    cpu = {k: [] for k in CONFIGS}
    wall = {k: [] for k in CONFIGS}
    loads = []
    split = breakdown(rf, tasks)
    for r in range(args.repeat):
        for name in (CONFIGS if r % 2 == 0 else CONFIGS[::-1]):
            w, c = timed_round(name, tasks, warm, me)
            wall[name].append(w)
            cpu[name].append(c)
        loads.append(os.getloadavg()[0])
    report(args, cpu, wall, loads, split)
    return 0


def report(args, cpu, wall, loads, split) -> None:
    """Print the table and the target figures."""
    n = args.samples
    mc = {k: statistics.median(v) for k, v in cpu.items()}
    mw = {k: statistics.median(v) for k, v in wall.items()}
    print(f"campaign benchmark: {n} samples of {args.duration:g} s simulated, "
          f"{args.repeat} rounds in alternating order, medians (cores: {os.cpu_count()}, "
          f"load average during the rounds {min(loads):.1f}-{max(loads):.1f})")
    print("  every side: the same samples from a warm state (file bound, FMUs loaded); a "
          "cluster's start-up is not timed")
    print("  wall = the whole batch, submit to last result; CPU = user + system of this "
          "process (+ the workers for a cluster: client, scheduler, nannies, workers)")
    print(f"  {'':10s} {'wall s':>7s} {'samples/s':>10s} {'CPU s':>7s} {'CPU/sample':>11s}"
          f"   wall / CPU of each round")
    for k in CONFIGS:
        rounds = ", ".join(f"{w:.2f}/{c:.2f}" for w, c in zip(wall[k], cpu[k]))
        print(f"  {k:10s} {mw[k]:7.3f} {n / mw[k]:10.2f} {mc[k]:7.3f} "
              f"{mc[k] / n * 1e3:8.1f} ms   {rounds}")
    print(f"  a direct sample: {split['sample'] * 1e3:.1f} ms CPU = stepping loop "
          f"{split['loop'] * 1e3:.1f} ms + rest of simulate() "
          f"{(split['simulate'] - split['loop']) * 1e3:.1f} ms + the sample's other work "
          f"{(split['sample'] - split['simulate']) * 1e3:.1f} ms")
    speedup = mw["1 worker"] / mw["2 workers"]
    print(f"  speed-up 2 workers / 1 worker (samples per second, wall): {speedup:.2f}x "
          f"(target >= 1.8x); 2 workers / direct: {mw['direct'] / mw['2 workers']:.2f}x")
    overhead = (mc["1 worker"] - mc["direct"]) / n
    share = overhead / (mc["direct"] / n)
    print(f"  executor overhead per sample (CPU, 1 worker - direct): {overhead * 1e3:+.1f} ms "
          f"= {share * 100:+.1f} % of a direct sample's CPU time (target <= 5 % for 30 s "
          f"runs); 2 workers - direct: {(mc['2 workers'] - mc['direct']) / n * 1e3:+.1f} ms")


if __name__ == "__main__":
    sys.exit(main())
