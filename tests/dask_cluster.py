"""A real Dask cluster for tests: a ``dask scheduler`` and worker processes started on
localhost in their own working directory, stopped (SIGTERM, then kill) on exit."""

import contextlib
import json
import signal
import subprocess
import sys
import time
from pathlib import Path


def _start(cmd, cwd, log):
    return subprocess.Popen(cmd, cwd=cwd, stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True)


def _wait_for_workers(address: str, n: int, timeout: float = 120.0):
    from distributed import Client
    with Client(address, timeout="60s") as client:
        client.wait_for_workers(n, timeout=timeout)


def _scheduler_address(sched_file: Path, deadline: float) -> str:
    # The scheduler creates the file before it has written it: an empty or half-written
    # file is read again until it parses (seen under load: JSONDecodeError on "").
    while True:
        try:
            return json.loads(sched_file.read_text())["address"]
        except (FileNotFoundError, json.JSONDecodeError, KeyError):
            if time.monotonic() > deadline:
                raise RuntimeError(f"the dask scheduler wrote no address to {sched_file}")
            time.sleep(0.2)


@contextlib.contextmanager
def external_cluster(wd: Path, workers: int = 2):
    """Yields the scheduler's address once ``workers`` one-thread worker processes joined."""
    wd.mkdir(parents=True, exist_ok=True)
    sched_file = wd / "scheduler.json"
    procs = []
    with open(wd / "cluster.log", "wb") as log:
        try:
            procs.append(_start([sys.executable, "-m", "distributed.cli.dask_scheduler",
                                 "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                 "--scheduler-file", str(sched_file)], wd, log))
            address = _scheduler_address(sched_file, deadline=time.monotonic() + 120)
            for _ in range(workers):
                procs.append(_start([sys.executable, "-m", "distributed.cli.dask_worker",
                                     address, "--nthreads", "1", "--nworkers", "1",
                                     "--no-dashboard", "--host", "127.0.0.1"], wd, log))
            _wait_for_workers(address, workers)
            yield address
        finally:
            for p in procs[::-1]:
                p.send_signal(signal.SIGTERM)
            for p in procs[::-1]:
                try:
                    p.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    p.kill()
