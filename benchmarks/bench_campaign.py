"""Benchmark of campaign execution on dask.distributed (a report, not a test).

    python benchmarks/bench_campaign.py [--duration 30] [--samples 8] [--repeat 5]

Runs the same campaign samples (closed loop on the 0.5 m / 15 s sine with varied vehicle
mass and gyro bias, no logs, so every configuration does the same work) four ways, in
``--repeat`` rounds whose order alternates (direct, 1, 2 workers, 2 processes; then the
reverse; ...), and prints medians:

* ``direct``: one after the other in one process, as ``verify --jobs 1`` runs them;
* ``1 worker``: on the executor's embedded cluster (:func:`verifier.executor.local_cluster`)
  of 1 worker process;
* ``2 workers``: on the same kind of cluster of 2 worker processes;
* ``2 processes``: two plain processes at once, each running every other sample directly:
  what two simultaneous simulations get out of this machine without any executor (they
  share its caches and memory; a pure Python loop, the ``ceiling`` below, shares neither),
  the fair ceiling of the 2 workers' rate.

Each configuration lives in its own process (a child of this one), so no configuration's
scheduler, nannies or client share a process with another's, started afresh for every round:
the same work costs one process up to 10 % more CPU than another (where its memory landed),
so processes kept for all rounds made a side's median that of one process's luck, and the
overhead (a difference of a few %) swung by more than itself from one benchmark run to the
next. Each is in the same steady state before it is timed: the process (and each worker)
has run one untimed round of the same samples (file parsed and bound, FMU instances loaded
and kept). A round is timed inside its process. Measures, each over the same ``--samples`` samples:

* wall time [s] of the whole batch (``Executor.map`` returning, or the direct loop ending),
  the same clock on every side: samples per second, and the speed-up of 2 workers over 1
  (target >= 1.8x on 2 cores; other jobs on the machine lower it, so the load average is
  printed with it, and the speed-up two CPU-bound processes get over one after each round:
  the most any parallel run could show at that moment);
* CPU time [s] (each process's own CPU clock, ``time.process_time``, user + system of all
  its threads): of the configuration's process (for a cluster: the client, the scheduler
  and the nannies) plus its worker processes (read there through ``Client.run``), so the
  executor's own work is counted wherever it runs. The executor's overhead per sample is
  (1 worker - direct) / N in CPU time, as a share of the direct CPU time of a sample
  (target <= 5 % for 30 s runs): the median over the rounds of each round's pair (the two
  ran one after the other, so their difference carries less of the machine's drifting load
  than the difference of two medians taken at other moments; that one is printed too).
  It is split in two: the samples' own work (every configuration runs :func:`timed_task`,
  ``run_task`` on its thread's CPU clock: in the worker's task thread against the direct
  loop) and everything else (client, scheduler, nanny, the worker's other threads, the
  tasks and results). Each round's pair is printed with its two parts. An idle cluster's
  own cost (its ticks and heartbeats, CPU per second) is printed too.

It also prints where a direct sample's CPU goes: the master's stepping loop (with the
watcher's chunk copies of the requirements' signals), the rest of ``simulate()`` (the kept
FMU instances reset, the parameters of the sample's vehicle, the plan, initialization), and
the sample's other work (scenario and vehicle of the sample, requirement evaluation).
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

# Every process with the OpenBLAS thread count a Dask nanny gives the workers it spawns
# (distributed.nanny.pre-spawn-environ: the caller's OPENBLAS_NUM_THREADS, else 1), as
# `verify` runs too (verifier/cli.py). Without it the plain processes alone started OpenBLAS'
# pool, and a sample cost about 10 ms more CPU there than in a worker (98-107 against
# 88-96 ms), which made the executor look cheaper than direct runs. Set before NumPy is
# imported; the spawned processes inherit it.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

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

CONFIGS = ("direct", "1 worker", "2 workers", "2 processes")
#: how many processes serve a configuration: "2 processes" is two plain processes, each
#: running every other sample directly at the same time (the most 2 workers could reach on
#: this work: what sharing the machine costs the simulations, without any executor)
PROCESSES = {"2 processes": 2}
CLUSTERS = ("1 worker", "2 workers")


def breakdown(rf, tasks) -> dict[str, float]:
    """Median CPU seconds per direct sample: loop, rest of simulate(), rest of the sample."""
    from verifier.master.observers import StopWhenDecided
    from verifier.master.pool import reusing
    from verifier.requirements.early_stop import judge_for
    from verifier.requirements.single_run import simulate_scenario
    from verifier.requirements.tasks import run_task
    loop, sim, whole = [], [], []
    for t in tasks:
        models = {k: v for k, v in t.values.items() if k.startswith(("vehicle.", "design."))}
        fields = {k: v for k, v in t.values.items() if k not in models}
        scenario = rf.scenario_with(fields) if fields else rf.scenario
        judge = judge_for(rf, scenario, None, t.early_stop)
        # as run_task runs it: the requirements' signals watched and nothing else recorded,
        # or (no judge: early stop off) the whole record
        watch = dict(record=False, observers=[StopWhenDecided(judge.signals, judge)]) \
            if judge is not None else {}
        c0 = time.process_time()
        with reusing():   # as run_task runs it: the kept FMU instances, reset
            run = simulate_scenario(rf, scenario, None, t.ssp, varied=models, **watch)
        sim.append(time.process_time() - c0)
        loop.append(run.loop_cpu)
        c0 = time.process_time()
        run_task(t)
        whole.append(time.process_time() - c0)
    return {"loop": statistics.median(loop), "simulate": statistics.median(sim),
            "sample": statistics.median(whole)}


def _tasks(duration: float, samples: int, folder: Path):
    """(bound file, run tasks) of the benchmark campaign, its file written in ``folder``."""
    from verifier.requirements.loader import load_requirement_file
    from verifier.requirements.runs import resolve_system
    from verifier.requirements.signals import default_catalog
    from verifier.requirements.tasks import RunTask
    path = folder / "bench.yaml"
    # written whole, then renamed over: peers starting together write the same text, and
    # none may read it while another has it truncated
    part = folder / f"bench.yaml.{os.getpid()}"
    part.write_text(FILE.format(duration=f"{duration:g}", samples=samples))
    os.replace(part, path)
    rf = load_requirement_file(path)
    rf.bind(default_catalog(rf.system))
    ssp = resolve_system(rf)
    return rf, [RunTask.of(rf, f"sample-{i}", v, file=str(path), keep_plots=False, ssp=ssp)
                for i, v in enumerate(rf.campaign.sample_values(samples))]


#: CPU seconds [s] of this process's run_task calls, on the calling thread's clock: the
#: work itself, so a configuration's CPU splits into the samples' work and the rest
_WORK = [0.0]


def timed_task(task):
    """``run_task(task)``, its thread's CPU time added to :data:`_WORK` (direct and on the
    workers alike: every configuration runs this same function on the same tasks)."""
    from verifier.requirements.tasks import run_task
    c0 = time.thread_time()
    try:
        return run_task(task)
    finally:
        _WORK[0] += time.thread_time() - c0


def _work() -> float:
    return _WORK[0]


def serve(name: str, duration: float, samples: int, folder: str, conn) -> None:
    """One configuration in its own process: set up and warm up, then time a round of the
    samples for each ``"round"`` received, ``(wall s, CPU s, work CPU s)`` sent back
    (``"idle"``: 2 s of doing nothing), where the work is the samples' run_task calls on
    their threads' clocks (:func:`timed_task`)."""
    # by reference (a worker imports this module; spawn hands it this process's sys.path),
    # not this process's __main__
    from bench_campaign import _work, timed_task
    _, tasks = _tasks(duration, samples, Path(folder))
    owned = []
    cpu, work = time.process_time, _work
    if "/" in name:                 # one of a configuration's plain processes: its share
        part, parts = (int(x) for x in name.split("/")[1:])
        tasks = tasks[part::parts]
        name = "direct"
    if name == "direct":
        def batch():
            for t in tasks:
                timed_task(t)
    else:
        from verifier.executor import Executor, local_cluster
        cluster = local_cluster(int(name.split()[0]))
        ex = Executor(scheduler=cluster.scheduler_address)
        owned += [ex, cluster]

        def cpu():
            # each process's own CPU clock (ns resolution; psutil's is 10 ms ticks), read
            # in the workers by the client: the cost of that read is counted, once
            return time.process_time() + sum(ex.client().run(time.process_time).values())

        def work():
            return sum(ex.client().run(_work).values())

        def batch():
            ex.map(timed_task, tasks)
    batch()                       # the untimed round: file bound, FMUs loaded everywhere
    time.sleep(1.0)               # the start-up's last messages
    conn.send("ready")
    try:
        while (cmd := conn.recv()) != "stop":
            w0, c0, t0 = work(), cpu(), time.perf_counter()
            if cmd == "idle":
                time.sleep(2.0)
            else:
                batch()
            wall = time.perf_counter() - t0
            c1 = cpu()
            conn.send((wall, c1 - c0, work() - w0))
    finally:
        for thing in owned:
            thing.close()


def burn(conn) -> None:
    """A reference load: for each number received, that many CPU seconds of a pure Python
    loop, then "done" (the ceiling of a parallel speed-up on this machine right now)."""
    while (seconds := conn.recv()) is not None:
        t = time.process_time()
        while time.process_time() - t < seconds:
            pass
        conn.send("done")


def ceiling(burners, seconds: float = 0.3) -> float:
    """Speed-up of two burners over one: 2 x wall(1) / wall(2), for the same CPU each."""
    t0 = time.perf_counter()
    burners[0].send(seconds)
    burners[0].recv()
    one = time.perf_counter() - t0
    t0 = time.perf_counter()
    for b in burners:
        b.send(seconds)
    for b in burners:
        b.recv()
    return 2 * one / (time.perf_counter() - t0)


def start_peers(ctx, args, tmp: Path, peers: dict) -> None:
    """Fresh processes of each configuration in ``peers`` (name -> [(process, pipe)]), as
    each is started (so the caller stops them whatever happens next), then warmed up."""
    for name in CONFIGS:
        n = PROCESSES.get(name, 1)
        for i in range(n):
            here, there = ctx.Pipe()
            proc = ctx.Process(target=serve, args=(f"{name}/{i}/{n}" if n > 1 else name,
                                                   args.duration, args.samples, str(tmp),
                                                   there))
            proc.start()
            there.close()  # the child's end: a peer that dies is then an EOFError here
            peers.setdefault(name, []).append((proc, here))
    for proc, conn in (p for ps in peers.values() for p in ps):
        assert conn.recv() == "ready"


def time_round(processes, command: str = "round") -> tuple[float, float, float]:
    """(wall s, CPU s, work CPU s) of one round of a configuration's processes, started
    together: the longest wall, the sums of CPU and work."""
    for _, conn in processes:
        conn.send(command)
    got = [conn.recv() for _, conn in processes]
    return (max(g[0] for g in got), sum(g[1] for g in got), sum(g[2] for g in got))


def stop_peers(peers: dict) -> None:
    """Ends the processes of :func:`start_peers` (those still there)."""
    every = [p for ps in peers.values() for p in ps]
    for proc, conn in every:
        try:
            conn.send("stop")
        except OSError:
            pass
    for proc, _ in every:
        proc.join(timeout=60)
        if proc.is_alive():
            proc.terminate()
    peers.clear()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=30.0, help="simulated seconds per sample")
    ap.add_argument("--samples", type=int, default=8)
    ap.add_argument("--repeat", type=int, default=5, help="alternating rounds (median)")
    args = ap.parse_args(argv)

    import multiprocessing as mp

    from verifier.requirements.tasks import run_task

    tmp = Path(tempfile.mkdtemp(prefix="bench_campaign_"))
    rf, tasks = _tasks(args.duration, args.samples, tmp)
    for t in tasks:       # the breakdown's process in the same state as the others
        run_task(t)
    split = breakdown(rf, tasks)
    ctx = mp.get_context("spawn")
    peers: dict = {}
    cpu = {k: [] for k in CONFIGS}
    wall = {k: [] for k in CONFIGS}
    work = {k: [] for k in CONFIGS}
    loads, ceilings, burners = [], [], []
    try:
        for _ in range(2):
            here, there = ctx.Pipe()
            proc = ctx.Process(target=burn, args=(there,))
            proc.start()
            burners.append((proc, here))
        idle = {}
        for r in range(args.repeat):
            start_peers(ctx, args, tmp, peers)
            if r == 0:      # an idle cluster's own cost, once
                for name in CLUSTERS:
                    w, c, _ = time_round(peers[name], "idle")
                    idle[name] = c / w
            for name in (CONFIGS if r % 2 == 0 else CONFIGS[::-1]):
                w, c, u = time_round(peers[name])
                wall[name].append(w)
                cpu[name].append(c)
                work[name].append(u)
            stop_peers(peers)
            loads.append(os.getloadavg()[0])
            ceilings.append(ceiling([conn for _, conn in burners]))
    finally:
        stop_peers(peers)
        for proc, conn in burners:
            try:
                conn.send(None)
            except OSError:
                pass
            proc.join(timeout=60)
        shutil.rmtree(tmp, ignore_errors=True)
    split["idle"] = idle
    split["ceiling"] = ceilings
    report(args, cpu, wall, work, loads, split)
    return 0


def report(args, cpu, wall, work, loads, split) -> None:
    """Print the table and the target figures."""
    n = args.samples
    mc = {k: statistics.median(v) for k, v in cpu.items()}
    mw = {k: statistics.median(v) for k, v in wall.items()}
    print(f"campaign benchmark: {n} samples of {args.duration:g} s simulated, "
          f"{args.repeat} rounds in alternating order, medians (cores: {os.cpu_count()}, "
          f"load average during the rounds {min(loads):.1f}-{max(loads):.1f})")
    print("  every side: the same samples, each configuration in a fresh process every round, "
          "from a steady state (one untimed round first: file bound, FMUs loaded); start-up "
          "not timed")
    idle = ", ".join(f"{k} {v * 1e3:.1f} ms" for k, v in split["idle"].items())
    print("  wall = the whole batch, submit to last result; CPU = process_time of the "
          "configuration's process (+ its workers: client, scheduler, nannies, workers); an "
          f"idle cluster costs per second of CPU: {idle}")
    print(f"  {'':11s} {'wall s':>7s} {'samples/s':>10s} {'CPU s':>7s} {'CPU/sample':>11s}"
          f"   wall / CPU of each round")
    for k in CONFIGS:
        rounds = ", ".join(f"{w:.2f}/{c:.2f}" for w, c in zip(wall[k], cpu[k]))
        print(f"  {k:11s} {mw[k]:7.3f} {n / mw[k]:10.2f} {mc[k]:7.3f} "
              f"{mc[k] / n * 1e3:8.1f} ms   {rounds}")
    print(f"  a direct sample: {split['sample'] * 1e3:.1f} ms CPU = stepping loop "
          f"{split['loop'] * 1e3:.1f} ms + rest of simulate() "
          f"{(split['simulate'] - split['loop']) * 1e3:.1f} ms + the sample's other work "
          f"{(split['sample'] - split['simulate']) * 1e3:.1f} ms")
    speedup = mw["1 worker"] / mw["2 workers"]
    print(f"  speed-up 2 workers / 1 worker (samples per second, wall): {speedup:.2f}x "
          f"(target >= 1.8x); 2 workers / direct: {mw['direct'] / mw['2 workers']:.2f}x; "
          f"the machine's ceiling now (two CPU-bound processes against one, after each "
          f"round): {statistics.median(split['ceiling']):.2f}x "
          f"({', '.join(f'{x:.2f}' for x in split['ceiling'])})")
    own = [d / t for d, t in zip(wall["direct"], wall["2 processes"])]
    print(f"  the same samples in 2 plain processes at once (every other sample each, no "
          f"executor) against direct: {mw['direct'] / mw['2 processes']:.2f}x (rounds: "
          f"{', '.join(f'{x:.2f}' for x in own)}): this work's own ceiling now; 2 workers "
          f"reach {mw['2 processes'] / mw['2 workers'] * 100:.0f} % of their rate")
    # per round: the two configurations ran one after the other (the order alternates), so
    # the difference of a round's pair carries less of the load's drift than the difference
    # of the two medians, each taken at other moments
    def paired(of, a="1 worker", b="direct"):
        return statistics.median((x - y) / n for x, y in zip(of(a), of(b)))

    overhead = paired(lambda k: cpu[k])
    per = mc["direct"] / n
    print(f"  executor overhead per sample (CPU, 1 worker - direct, median of the rounds' "
          f"pairs): {overhead * 1e3:+.1f} ms = {overhead / per * 100:+.1f} % of a direct "
          f"sample's CPU time (target <= 5 % for 30 s runs); difference of the medians: "
          f"{(mc['1 worker'] - mc['direct']) / n * 1e3:+.1f} ms; 2 workers - direct: "
          f"{paired(lambda k: cpu[k], '2 workers') * 1e3:+.1f} ms")
    same = paired(lambda k: work[k])
    rest = paired(lambda k: [c - u for c, u in zip(cpu[k], work[k])])
    print(f"  of which (medians of the pairs): the samples' run_task calls on their thread's "
          f"clock, in the worker's task thread against the direct loop: {same * 1e3:+.1f} ms "
          f"({statistics.median(work['direct']) / n * 1e3:.1f} ms direct); everything else "
          f"(client, scheduler, nanny, the worker's other threads, tasks and results): "
          f"{rest * 1e3:+.1f} ms")
    w2 = paired(lambda k: work[k], "2 workers")
    r2 = paired(lambda k: [c - u for c, u in zip(cpu[k], work[k])], "2 workers")
    print(f"  2 workers - direct, the same split: samples' work {w2 * 1e3:+.1f} ms, everything "
          f"else {r2 * 1e3:+.1f} ms")
    rounds = zip(cpu["1 worker"], cpu["direct"], work["1 worker"], work["direct"])
    print("  each round's pair (overhead = samples' work + everything else), ms per sample: "
          + ", ".join(f"{(c1 - cd) / n * 1e3:+.1f} = {(u1 - ud) / n * 1e3:+.1f} "
                      f"{((c1 - u1) - (cd - ud)) / n * 1e3:+.1f}"
                      for c1, cd, u1, ud in rounds))


if __name__ == "__main__":
    sys.exit(main())
