"""Evaluate independent tasks on dask.distributed: the one execution path of sweeps, searches
and campaigns (and of anything else that runs many closed-loop simulations).

Entry point::

    from verifier.executor import Executor
    with Executor(jobs=2) as ex:                      # or Executor(scheduler="tcp://host:8786")
        done = ex.map(fn, items, progress=callback)   # results in item order
    done.results, done.complete, done.finished

``fn`` must be a module-level function (workers import it by name) and ``items`` plain,
picklable values (paths, quantity texts); ``fn(item)`` must depend on ``item`` alone, so the
results are identical for any number of workers, any batch size and any completion order.
For closed-loop runs use :func:`verifier.requirements.runs.run_tasks`, which maps the
run-task tuples of a requirement file through this executor.

Where the work runs:

- ``scheduler`` (or the ``DASK_SCHEDULER_ADDRESS`` environment variable) names an existing
  Dask cluster; its workers must import this package and see the same paths (requirement
  files, the FMU cache, the report folder), e.g. workers on this machine or on a shared
  file system;
- otherwise an embedded ``LocalCluster`` of ``jobs`` worker processes, one thread each
  (the FMUs are not thread-safe and the simulation is CPU-bound), started on the first
  :meth:`Executor.map` and kept until :meth:`Executor.close`;
- ``jobs == 1`` without a scheduler, or a single item, runs in this process: the same
  function on the same items, without the start-up of a cluster.

Items are sent in batches (one Dask task per batch, :func:`default_batch_size`) so the
scheduler's per-task cost is shared. A worker that dies (killed, out of memory) costs only
the batch it was running: the scheduler gives that batch to another worker (up to
``distributed.scheduler.allowed-failures`` times, 3 by default). An exception raised by
``fn`` is not retried (the same input fails the same way): it cancels the rest and is
re-raised here. Ctrl-C (KeyboardInterrupt) cancels what is queued and returns what finished,
with ``complete = False``, so the caller can write a report marked incomplete.
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

#: environment variable naming an existing scheduler (the one Dask itself reads)
SCHEDULER_ENV = "DASK_SCHEDULER_ADDRESS"

#: Dask settings of the embedded cluster. Its work is long CPU-bound batches, and Dask's
#: defaults for interactive, many-small-task work cost CPU the simulations need: the
#: statistical profiler samples the running task's stack every 10 ms and the GIL monitor
#: every 1 ms (together about 15 % of a sample's CPU, measured with
#: benchmarks/bench_campaign.py), and every server's event-loop watchdog ticks every 20 ms,
#: the nanny's memory monitor every 100 ms, the system monitor every 500 ms (together 7 % of a
#: core while idle; 0.8 % with the values here). A worker over its memory limit is still
#: restarted, within a second instead of 0.1 s; nothing else changes (the dashboard shows no
#: task profile). The nanny's MALLOC_TRIM_THRESHOLD_=65536 for its workers is unset: a fixed
#: threshold turns off glibc's adaptive mmap threshold, so a run's arrays of more than 128 KiB
#: were mapped and unmapped at every allocation, about 3 ms (4 %) more CPU per 30 s sample
#: (2.7 ms in a worker, 3.8 ms in a plain process, medians of alternating rounds); the
#: memory a worker hands back to the system only matters for long-lived large data, which
#: its tasks do not keep. The nanny no longer sets it; a value in this process's environment
#: (the user's, or one a default-configured nanny of another cluster in this process wrote
#: there) still reaches the workers, as the user's choice. The nannies read this when they
#: are created, inside :func:`local_cluster`'s ``with``. An existing cluster
#: (``--scheduler``) keeps its own settings.
QUIET_CLUSTER = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.system-monitor.gil.enabled": False,
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.admin.system-monitor.disk": False,
    "distributed.admin.tick.interval": "500ms",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
}


def default_jobs() -> int:
    """Cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def default_batch_size(n_items: int, workers: int) -> int:
    """Items per Dask task: about two batches per worker (so a slow batch or a lost worker
    delays the end by half a worker's share at most), at most 8 items (so progress and
    Ctrl-C stay responsive). A task costs about 8 ms of CPU in the scheduler, the client
    and the worker (measured with benchmarks/bench_campaign.py): 8 % of a 30 s closed-loop
    run of 0.1 s, so a run alone in a batch pays it in full."""
    if n_items <= 0:
        return 1
    return max(1, min(8, n_items // (2 * max(1, workers))))


@dataclass
class Mapped:
    """Outcome of :meth:`Executor.map`: ``results[i]`` is ``fn(items[i])``, or None for an
    item that did not finish (only when ``complete`` is False)."""

    results: list[Any]
    complete: bool = True
    finished: int = 0
    done: list[bool] = field(default_factory=list)   #: which items finished

    @property
    def interrupted(self) -> bool:
        return not self.complete


def run_batch(fn: Callable, items: Sequence) -> list:
    """One Dask task: ``fn`` on each item of the batch, in order (runs on a worker)."""
    return [fn(item) for item in items]


def local_cluster(workers: int):
    """The embedded cluster: ``workers`` processes of one thread each (the FMUs are not
    thread-safe and the work is CPU-bound), :data:`QUIET_CLUSTER` settings, the dashboard on
    a free port (a fixed one may be taken by another cluster)."""
    import dask
    from distributed import LocalCluster
    # the scheduler and the nannies read the settings when they start; each nanny hands
    # ``config`` to the worker process it spawns, and again to one it respawns after a crash
    # (what it copied of the global settings is restored when the ``with`` ends)
    with dask.config.set(QUIET_CLUSTER):
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                            dashboard_address=":0", silence_logs=logging.ERROR,
                            config=dict(QUIET_CLUSTER))


def _ignore_interrupt_plugin():
    """Worker plugin (also for workers restarted later): SIGINT is ignored on the worker, so
    an interrupted run is cancelled by the client rather than killed with a traceback.
    Defined on first use: importing distributed costs a second, not needed in process."""
    from distributed.diagnostics.plugin import WorkerPlugin

    class IgnoreInterrupt(WorkerPlugin):
        def setup(self, worker):
            import signal
            import threading
            if threading.current_thread() is threading.main_thread():
                signal.signal(signal.SIGINT, signal.SIG_IGN)

    return IgnoreInterrupt()


class Executor:
    """Runs :meth:`map` on an embedded LocalCluster, an existing scheduler, or in process.

    ``jobs``: worker processes of the embedded cluster (default: the number of cores);
    ``scheduler``: address of an existing scheduler (default: ``$DASK_SCHEDULER_ADDRESS``);
    ``batch_size``: items per task (default :func:`default_batch_size`)."""

    def __init__(self, jobs: int | None = None, scheduler: str | None = None, *,
                 batch_size: int | None = None):
        if jobs is not None and jobs < 1:
            raise ValueError(f"jobs must be at least 1, got {jobs}")
        self.jobs = jobs or default_jobs()
        env = os.environ.get(SCHEDULER_ENV, "").strip()
        self.scheduler = scheduler or env or None
        self.batch_size = batch_size
        self._client = None
        self._cluster = None

    # ----------------------------------------------------------------------------------

    def __enter__(self) -> "Executor":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def in_process(self, n_items: int) -> bool:
        """Whether ``n_items`` items run in this process: no scheduler, and one job or one item."""
        return self.scheduler is None and (self.jobs <= 1 or n_items <= 1)

    def client(self):
        """The Dask client (the cluster is started or connected on first use)."""
        if self._client is None:
            from distributed import Client
            if self.scheduler is not None:
                try:
                    self._client = Client(self.scheduler, timeout="10s")
                except (OSError, TimeoutError) as exc:
                    from .errors import InputError
                    raise InputError(f"cannot connect to the Dask scheduler at "
                                     f"{self.scheduler}: {exc}", field="--scheduler") from None
            else:
                self._cluster = local_cluster(self.jobs)
                self._client = Client(self._cluster)
                # Ctrl-C at a terminal reaches the whole process group: the embedded workers
                # leave it to this process, which cancels them and writes the report
                self._client.register_plugin(_ignore_interrupt_plugin(),
                                             name="verify-ignore-sigint")
        return self._client

    def workers(self) -> int:
        """Worker threads available (1 in process)."""
        if self._client is None and self.scheduler is None:
            return self.jobs
        info = self.client().scheduler_info()
        return max(1, sum(w.get("nthreads", 1) for w in info.get("workers", {}).values()))

    def close(self) -> None:
        """Shuts down the Dask client and the cluster this executor started (quietly); may be
        called twice."""
        client, cluster = self._client, self._cluster
        self._client = self._cluster = None
        # the cluster's shutdown chatter (closed streams of stopped workers) is not news
        quiet = [logging.getLogger(n) for n in ("distributed", "tornado")]
        levels = [lg.level for lg in quiet]
        for lg in quiet:
            lg.setLevel(logging.CRITICAL)
        try:
            if client is not None:
                client.close()
            if cluster is not None:
                cluster.close()
        finally:
            for lg, level in zip(quiet, levels):
                lg.setLevel(level)

    # ----------------------------------------------------------------------------------

    def map(self, fn: Callable, items: Sequence, *,
            progress: Callable[[int, Any], None] | None = None,
            batch_size: int | None = None) -> Mapped:
        """``[fn(x) for x in items]`` on the cluster; ``progress(index, result)`` is called
        here, in completion order, as each item's batch arrives."""
        items = list(items)
        n = len(items)
        out = Mapped(results=[None] * n, complete=True, finished=0, done=[False] * n)

        def take(i: int, value: Any) -> None:
            out.results[i] = value
            out.done[i] = True
            out.finished += 1
            if progress is not None:
                progress(i, value)

        if n == 0:
            return out
        if self.in_process(n):
            try:
                for i, item in enumerate(items):
                    take(i, fn(item))
            except KeyboardInterrupt:
                out.complete = False
            return out

        client = self.client()
        size = batch_size or self.batch_size or default_batch_size(n, self.workers())
        from distributed import as_completed
        batches = [list(range(start, min(start + size, n))) for start in range(0, n, size)]
        # one graph update for all batches; results fetched on the client's own event loop
        # (as_completed otherwise waits on the default client's loop, and a process with
        # two clients, such as the benchmark's, then sees each result up to seconds late)
        submitted = client.map(run_batch, [fn] * len(batches),
                               [[items[i] for i in idx] for idx in batches], pure=False)
        futures = dict(zip(submitted, batches))
        try:
            for fut, values in as_completed(submitted, loop=client.loop, with_results=True):
                for i, value in zip(futures[fut], values):
                    take(i, value)
        except KeyboardInterrupt:
            out.complete = False
            self._cancel(futures)
        except BaseException:
            self._cancel(futures)
            raise
        return out

    def _cancel(self, futures) -> None:
        try:
            self._client.cancel(list(futures), force=True)
        except Exception:  # the cluster may already be going down (Ctrl-C reached it too)
            pass

