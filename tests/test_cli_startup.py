"""Start-up of the command line: a run imports only what it uses, and NumPy starts without
OpenBLAS' thread pool unless the user chose a thread count."""

from __future__ import annotations

import json
import os
import gzip
import subprocess
import sys

from verifier.master.run import default_ssp


def _python(code: str, cwd, env) -> list:
    cp = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                        cwd=cwd, env=env, timeout=300)
    assert cp.returncode == 0, cp.stderr
    return json.loads(cp.stdout.strip().splitlines()[-1])


def _env(**extra) -> dict:
    # the compiled kernel whatever the caller chose: the Python reference loop copies rows
    # through NumPy views
    env = {k: v for k, v in os.environ.items()
           if k not in ("OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS",
                        "VERIFIER_KERNEL")}
    return {**env, **extra}


def _imports_of_a_run(tmp_path, args: list[str], heavy: list[str]) -> tuple[int, list[str]]:
    """(exit status, the modules of ``heavy`` loaded) of ``verify simulate`` on a 0.2 s sine
    run with ``args``, in a fresh interpreter."""
    scen = tmp_path / "s.yaml"
    scen.write_text("scenario:\n  duration: 0.2 s\n  step: 1 ms\n"
                    "  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}\n")
    code = ("import sys, json\nfrom verifier.cli import main\n"
            f"rc = main(['simulate', {str(scen)!r}, *{args!r}])\n"
            f"print(json.dumps([rc, [m for m in {heavy!r} if m in sys.modules]]))\n")
    rc, loaded = _python(code, tmp_path, _env())
    return rc, loaded


def test_a_run_imports_no_pint_design_or_plotting(tmp_path):
    """``verify simulate --no-log`` imports only what a run uses: not fmpy (the master reads
    the model description and loads the library itself), nor the SSP or log writer, nor
    difflib (wanted only for a misspelt name), nor NumPy (no observer reads the points: the
    chunk storage is ctypes)."""
    heavy = ["numpy", "pint", "scipy", "control", "matplotlib", "dask", "jinja2", "fmpy", "attr",
             "verifier.design", "verifier.requirements", "verifier.report",
             "verifier.fmubuild.builder", "verifier.system.ssp_write", "verifier.log.writer",
             "difflib"]
    assert _imports_of_a_run(tmp_path, ["--ssp", str(default_ssp()), "--no-log"], heavy) \
        == (0, [])


def test_a_logged_run_imports_no_numpy(tmp_path):
    """``verify simulate --log`` with the compiled kernel: the records are filled by C from
    the kernel's ctypes chunk storage, so NumPy (and the rest of the heavy list) stays out;
    the log is complete."""
    heavy = ["numpy", "pint", "scipy", "fmpy", "mcap", "google.protobuf"]
    log_path = tmp_path / "r.mcap"
    assert _imports_of_a_run(tmp_path, ["--ssp", str(default_ssp()), "--log", str(log_path)],
                             heavy) == (0, [])
    from verifier.log import read_log

    log = read_log(log_path)
    assert log.status == "completed" and len(log["plant.theta"]) == 201


def test_a_run_on_the_default_system_imports_neither_fmpy_nor_the_builder(tmp_path):
    """Without ``--ssp`` a run checks the cached build of the default FMUs (its key hashes the
    FMI headers fmpy ships and the installed versions): that check imports neither fmpy, nor
    the FMU builder, nor ``importlib.metadata``, nor NumPy."""
    default_ssp()  # the cache is built (or already there): this run only checks it
    heavy = ["numpy", "fmpy", "attr", "verifier.fmubuild.builder", "importlib.metadata",
             "email"]
    assert _imports_of_a_run(tmp_path, ["--no-log"], heavy) == (0, [])


def _threads_after_numpy() -> str:
    # the threads of this process once NumPy (and so OpenBLAS) is loaded, counted by the kernel
    return ("import os, json, verifier.cli, numpy\n"
            "print(json.dumps([len(os.listdir('/proc/self/task')), "
            "os.environ.get('OPENBLAS_NUM_THREADS')]))\n")


def test_numpy_starts_without_a_blas_thread_pool(tmp_path):
    assert _python(_threads_after_numpy(), tmp_path, _env()) == [1, "1"]


def test_a_users_thread_count_is_kept(tmp_path):
    threads, var = _python(_threads_after_numpy(), tmp_path, _env(OMP_NUM_THREADS="2"))
    assert var is None and threads == 2
    threads, var = _python(_threads_after_numpy(), tmp_path, _env(OPENBLAS_NUM_THREADS="2"))
    assert var == "2" and threads == 2


def _buffered_env() -> dict:
    """The environment without PYTHONUNBUFFERED, which would hide lost buffers (it also makes
    the C library's stdout unbuffered when it is not a terminal)."""
    return {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}


def test_the_fast_exit_keeps_atexit_work_c_stdio_and_the_status(tmp_path):
    out, done = tmp_path / "stdout.txt", tmp_path / "atexit.txt"
    code = (f"import atexit, ctypes, sys\nfrom verifier.cli import exit_now\n"
            f"atexit.register(lambda: open({str(done)!r}, 'w').close())\n"
            "print('to stdout;', end=''); sys.stderr.write('to stderr')\n"
            "sys.stdout.flush(); ctypes.CDLL(None).printf(b'printed by C')\n"
            "exit_now(3)\nprint('not reached')\n")
    with open(out, "w") as stdout:  # a file, not a pipe or terminal: C stdio fully buffers
        cp = subprocess.run([sys.executable, "-c", code], stdout=stdout,
                            stderr=subprocess.PIPE, text=True, timeout=60, env=_buffered_env())
    assert cp.returncode == 3
    assert out.read_text() == "to stdout;printed by C" and cp.stderr == "to stderr"
    assert done.exists()


def test_the_fast_exit_is_not_taken_while_a_file_is_open_for_writing(tmp_path):
    """A gzip stream completes its file (trailer and CRC) only when closed: with one left open,
    exit_now returns and the normal exit's finalizers close it."""
    gz = tmp_path / "left-open.gz"
    code = (f"import gzip\nfrom verifier.cli import exit_now\n"
            f"f = gzip.open({str(gz)!r}, 'wt'); f.write('never closed')\n"
            "exit_now(3)\nprint('returned', end='')\n")
    cp = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                        timeout=60, env=_buffered_env())
    assert cp.returncode == 0 and cp.stdout == "returned"
    assert gzip.decompress(gz.read_bytes()) == b"never closed"


def test_the_fast_exit_waits_for_a_normal_exit_while_another_thread_runs(tmp_path):
    code = ("import threading, time\nfrom verifier.cli import exit_now\n"
            "t = threading.Thread(target=time.sleep, args=(0.2,)); t.start()\n"
            "exit_now(3)\nprint('returned')\n")
    cp = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                        timeout=60)
    assert cp.returncode == 0 and cp.stdout == "returned\n"


def test_the_program_exits_with_mains_status_and_message(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("scenario:\n  duration: 3 m\n")
    cp = subprocess.run([sys.executable, "-m", "verifier.cli", "simulate", str(bad),
                         "--no-log"], capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert cp.returncode == 2
    assert cp.stderr.startswith("error: ") and "duration" in cp.stderr and \
        "wrong dimension" in cp.stderr and len(cp.stderr.splitlines()) == 1


def test_a_logged_run_imports_no_metadata_parser_or_protobuf_library(tmp_path):
    """``verify simulate --log``: the log's versions and schemas need neither
    ``importlib.metadata`` (with ``email``) nor ``google.protobuf``; the log still reads."""
    scen = tmp_path / "s.yaml"
    scen.write_text("scenario:\n  duration: 0.2 s\n  step: 1 ms\n"
                    "  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}\n")
    heavy = ["importlib.metadata", "email", "google.protobuf", "pint", "scipy"]
    log = tmp_path / "run.mcap"
    code = ("import sys, json\nfrom verifier.cli import main\n"
            f"rc = main(['simulate', {str(scen)!r}, '--ssp', {str(default_ssp())!r}, "
            f"'--log', {str(log)!r}])\n"
            f"print(json.dumps([rc, [m for m in {heavy!r} if m in sys.modules]]))\n")
    rc, loaded = _python(code, tmp_path, _env())
    assert rc == 0 and loaded == []
    from importlib import metadata

    from verifier.log import read_log
    got = read_log(log)
    assert got.metadata["versions"]["numpy"] == metadata.version("numpy")
    assert got.metadata["versions"]["pint"] == metadata.version("pint")
    assert len(got["plant.theta"].values) == 201


def test_the_systems_lazy_names_are_listed_and_each_resolves():
    # verifier.system loads its readers and writers on first use (a run imports only what it
    # needs); dir() and `from verifier.system import *` must still offer every public name
    import verifier.system as system
    listed = dir(system)
    for name in system.__all__:
        assert name in listed
        assert getattr(system, name) is not None
