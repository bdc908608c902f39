"""Does a campaign sample cost more CPU in a Dask worker than in a plain process? (a report)

    python benchmarks/bench_task_thread.py [--samples 8] [--rounds 3] [--repeat 2]

The same ``run_task`` calls (the campaign samples of benchmarks/bench_campaign.py, 30 s
simulated each) timed on the calling thread's CPU clock (``time.thread_time``; the
process's clock is printed too) in four places, each a fresh process (spawned), warmed up
by one untimed round (file bound, FMU instances loaded and kept by that thread):

* ``main``: the main thread of a plain process, as ``verify --jobs 1`` runs them;
* ``thread``: a plain ``threading.Thread`` of a plain process (a Dask worker runs tasks
  in a thread of its executor, not in its main thread);
* ``trim``: the main thread of a plain process started with ``MALLOC_TRIM_THRESHOLD_=65536``,
  which a Dask nanny sets for its worker by default (``distributed.nanny.pre-spawn-environ``;
  the embedded cluster unsets it, :data:`verifier.executor.QUIET_CLUSTER`, so ``dask`` runs
  without it: ``trim`` against ``main`` is what the setting would cost);
* ``dask``: inside one task on the worker of the executor's embedded cluster
  (:func:`verifier.executor.local_cluster`, one worker of one thread).

The places run in alternating order (main, thread, trim, dask; then the reverse; ...) and
the medians of every sample's CPU time are printed: a difference between them is what the
place itself costs the same work (the executor's own CPU is bench_campaign's business).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

# Every process with the OpenBLAS thread count a Dask nanny gives its workers (the
# caller's OPENBLAS_NUM_THREADS, else 1), as `verify` runs too (verifier/cli.py); without it
# the plain processes alone started OpenBLAS' pool, about 10 ms more CPU per sample. Set
# before NumPy is imported; the spawned processes inherit it.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

PLACES = ("main", "thread", "trim", "dask")


def timed(tasks) -> list[tuple[float, float]]:
    """(thread CPU s, process CPU s) of ``run_task`` on each task, on this thread."""
    from verifier.requirements.tasks import run_task
    out = []
    for t in tasks:
        c0, p0 = time.thread_time(), time.process_time()
        run_task(t)
        out.append((time.thread_time() - c0, time.process_time() - p0))
    return out


def child(place: str, samples: int, rounds: int, folder: str, conn) -> None:
    """One place in its own process: a warm-up round, then ``rounds`` timed rounds sent back."""
    from bench_campaign import _tasks   # by reference: a Dask worker imports it
    from bench_task_thread import timed
    _, tasks = _tasks(30.0, samples, Path(folder))
    if place == "dask":
        from distributed import Client

        from verifier.executor import local_cluster
        cluster = local_cluster(1)
        client = Client(cluster)
        client.submit(timed, tasks, pure=False).result()
        got = [client.submit(timed, tasks, pure=False).result() for _ in range(rounds)]
        client.close()
        cluster.close()
    elif place == "thread":
        box = {}

        def body():
            timed(tasks)
            box["got"] = [timed(tasks) for _ in range(rounds)]

        th = threading.Thread(target=body)
        th.start()
        th.join()
        got = box["got"]
    else:
        timed(tasks)
        got = [timed(tasks) for _ in range(rounds)]
    conn.send(got)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=8)
    ap.add_argument("--rounds", type=int, default=3, help="timed rounds per process")
    ap.add_argument("--repeat", type=int, default=2, help="processes per place (alternating)")
    args = ap.parse_args(argv)
    folder = tempfile.mkdtemp(prefix="bench_task_thread_")
    ctx = mp.get_context("spawn")
    got: dict[str, list] = {p: [] for p in PLACES}
    loads = []
    for r in range(args.repeat):
        for place in (PLACES if r % 2 == 0 else PLACES[::-1]):
            saved = os.environ.get("MALLOC_TRIM_THRESHOLD_")
            if place == "trim":   # the child reads it as glibc starts
                os.environ["MALLOC_TRIM_THRESHOLD_"] = "65536"
            here, there = ctx.Pipe()
            proc = ctx.Process(target=child, args=(place, args.samples, args.rounds, folder,
                                                   there))
            proc.start()
            if place == "trim":
                if saved is None:
                    os.environ.pop("MALLOC_TRIM_THRESHOLD_")
                else:
                    os.environ["MALLOC_TRIM_THRESHOLD_"] = saved
            for rnd in here.recv():
                got[place] += rnd
            proc.join()
            loads.append(os.getloadavg()[0])
    print(f"run_task CPU per sample, {args.samples} samples of 30 s x {args.rounds} rounds x "
          f"{args.repeat} processes per place, alternating, medians (cores: {os.cpu_count()}, "
          f"load average {min(loads):.1f}-{max(loads):.1f})")
    base = statistics.median(t for t, _ in got["main"])
    for place in PLACES:
        th = statistics.median(t for t, _ in got[place])
        pr = statistics.median(p for _, p in got[place])
        print(f"  {place:7s} thread CPU {th * 1e3:6.1f} ms ({(th - base) * 1e3:+5.1f} ms against "
              f"main)   process CPU {pr * 1e3:6.1f} ms   ({len(got[place])} samples)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
