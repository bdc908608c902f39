"""Executor.map awaits its results on its own client's event loop, not on the default
client's: in a process with two clients (the campaign benchmark's clusters, a tool that
connects to two schedulers) the older client's results must not wait on the newer's loop.

Two real Dask clusters (scheduler and one worker each) run in this process
(``processes=False``: what is tested happens in the client's process, and in-process
clusters start in a fraction of a second). The newer client's event loop is held busy by a
callback that blocks until the test releases it: the older executor's map must finish
meanwhile. Before results were awaited on the client's loop (``as_completed(loop=...)``)
it waited for the release (checked by hand: the map stayed unfinished for the whole wait).
"""

import threading

import pytest

pytest.importorskip("distributed")


def square(x):
    return x * x


def test_results_do_not_wait_on_another_clients_loop():
    from distributed import LocalCluster

    from verifier.executor import Executor

    clusters = [LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                             dashboard_address=":0") for _ in range(2)]
    older, newer = (Executor(scheduler=c.scheduler_address) for c in clusters)
    release = threading.Event()
    out = {}
    mapper = threading.Thread(target=lambda: out.update(done=older.map(square, range(6))),
                              daemon=True)
    try:
        older.client()
        newer.client()          # now the default client
        assert older.client().loop is not newer.client().loop
        newer.client().loop.add_callback(release.wait)   # the newer loop is held busy
        mapper.start()
        mapper.join(timeout=60)
        assert "done" in out, "the map waited on the other client's event loop"
        assert out["done"].complete
        assert out["done"].results == [x * x for x in range(6)]
    finally:
        release.set()
        if mapper.is_alive():
            mapper.join(timeout=60)
        for thing in (older, newer, *clusters):
            thing.close()


def _worker_environ():
    import os
    return {k: os.environ.get(k) for k in ("MALLOC_TRIM_THRESHOLD_", "OPENBLAS_NUM_THREADS")}


def test_the_embedded_clusters_workers_keep_glibcs_adaptive_malloc(monkeypatch):
    # Dask's nanny sets MALLOC_TRIM_THRESHOLD_ for its workers, which fixes glibc's mmap
    # threshold (a run's large arrays then map and unmap at every allocation); the embedded
    # cluster unsets it, and keeps the one-thread BLAS a worker needs
    import os

    import dask

    from verifier.cli import BLAS_THREADS
    from verifier.executor import Executor, local_cluster

    # the premise: Dask's own default sets it
    assert dask.config.get("distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_")
    for name in ("MALLOC_TRIM_THRESHOLD_", *BLAS_THREADS):
        monkeypatch.delenv(name, raising=False)
    before = dict(os.environ)
    cluster = local_cluster(1)
    try:
        with Executor(scheduler=cluster.scheduler_address) as ex:
            (env,) = ex.client().run(_worker_environ).values()
        leaked = {k: v for k, v in os.environ.items() if before.get(k) != v}
    finally:
        cluster.close()
        os.environ.clear()      # the nanny writes its variables here: later tests get none
        os.environ.update(before)
    assert env == {"MALLOC_TRIM_THRESHOLD_": None, "OPENBLAS_NUM_THREADS": "1"}
    assert "MALLOC_TRIM_THRESHOLD_" not in leaked   # nor set in this process
