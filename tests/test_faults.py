"""Faults around a run: a planted ``.partial`` link, a full disk, an output under a file,
SIGTERM and SIGKILL, numerical warnings, an unreadable ``system:`` and an unsolvable
``design:``. Each ends with one located line (or a readable log), never a traceback, and
leaves no temporary folder behind."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from verifier.errors import ToolError
from verifier.log.reader import read_log
from verifier.log.writer import LogWriter
from verifier.tempdirs import RUN_PREFIX, remove_stale, run_dir


def test_partial_symlink_is_replaced_not_followed(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me")
    log = tmp_path / "run.mcap"
    os.symlink(victim, tmp_path / "run.mcap.partial")
    w = LogWriter(log)
    w.metadata("x", {"a": "b"})
    w.close({"status": "completed"})
    assert victim.read_text() == "keep me"
    assert log.is_file() and not log.is_symlink()
    assert read_log(log).metadata["x"] == {"a": "b"}


def test_disk_full_names_the_log_and_removes_the_partial(tmp_path):
    if not Path("/dev/full").exists():
        pytest.skip("no /dev/full")
    log = tmp_path / "run.mcap"
    w = LogWriter(log)
    # the kernel's own ENOSPC: every write to /dev/full fails with "No space left on device"
    w._stream.raw.close()
    w._stream.raw = open("/dev/full", "wb", buffering=0)
    with pytest.raises(ToolError) as info:
        w.metadata("big", {"k": "x" * 10})
        w.close({"status": "completed"})
    assert f"cannot write log {log}: No space left on device" in str(info.value)
    assert not (tmp_path / "run.mcap.partial").exists() and not log.exists()
    w.close()   # the run's finally calls close again: nothing more is raised


def test_log_under_a_regular_file(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(ToolError, match="is a file, not a folder"):
        LogWriter(tmp_path / "file" / "run.mcap")


def test_stale_run_folders_of_dead_processes_are_removed(tmp_path):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp_path / f"{RUN_PREFIX}{dead.pid}-abc"
    (stale / "fmu").mkdir(parents=True)
    mine_alive = tmp_path / f"{RUN_PREFIX}{os.getppid()}-abc"   # a live process: kept
    mine_alive.mkdir()
    old_style = tmp_path / f"{RUN_PREFIX}xyz"                   # no pid: kept
    old_style.mkdir()
    new = run_dir(tmp_path)
    assert not stale.exists() and mine_alive.exists() and old_style.exists()
    assert new.name.startswith(f"{RUN_PREFIX}{os.getpid()}-") and new.is_dir()
    assert remove_stale(tmp_path) == []


LONG = "scenario:\n  duration: 600 s\n  step: 1 ms\n"


def _start(tmp_path):
    scen = tmp_path / "long.yaml"
    scen.write_text(LONG)
    env = dict(os.environ, TMPDIR=str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir(exist_ok=True)
    proc = subprocess.Popen([sys.executable, "-m", "verifier.cli", "simulate", str(scen),
                             "--log", str(tmp_path / "run.mcap")], cwd=tmp_path, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    partial = tmp_path / "run.mcap.partial"
    while not (partial.exists() and partial.stat().st_size > 0):   # the steps have started
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.05)
    time.sleep(0.5)
    return proc, env


def test_sigterm_is_handled_like_ctrl_c(tmp_path):
    proc, _ = _start(tmp_path)
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    assert err.strip() == "terminated"
    log = read_log(tmp_path / "run.mcap")        # what ran stays readable
    assert log.status == "error" and len(log["plant.theta"].t) > 10
    assert not list((tmp_path / "tmp").glob(f"{RUN_PREFIX}*"))


def test_sigkill_leftover_is_removed_by_the_next_run(tmp_path):
    proc, env = _start(tmp_path)
    proc.kill()
    proc.communicate(timeout=60)
    left = list((tmp_path / "tmp").glob(f"{RUN_PREFIX}{proc.pid}-*"))
    assert left                                  # SIGKILL cannot clean up...
    short = tmp_path / "short.yaml"
    short.write_text("scenario:\n  duration: 0.01 s\n")
    cp = subprocess.run([sys.executable, "-m", "verifier.cli", "simulate", str(short),
                         "--log", str(tmp_path / "s.mcap")], cwd=tmp_path, env=env,
                        capture_output=True, text=True, timeout=120)
    assert cp.returncode == 0, cp.stderr
    assert not any(p.exists() for p in left)     # ...the next run does
    assert not list((tmp_path / "tmp").glob(f"{RUN_PREFIX}*"))


def _cli(tmp_path, *args):
    cp = subprocess.run([sys.executable, "-m", "verifier.cli", *args], cwd=tmp_path,
                        capture_output=True, text=True, timeout=300)
    assert "Traceback" not in cp.stderr
    return cp.returncode, cp.stderr.strip()


def test_numerical_warnings_become_one_line(tmp_path):
    # RuntimeWarnings raised inside a command become one summary line on stderr
    code = ("import warnings, numpy as np, verifier.commands.design as d\n"
            "orig = d.run\n"
            "def run(args):\n"
            "    np.float64(1e308) * 10\n"
            "    np.log(np.zeros(3))\n"
            "    return orig(args)\n"
            "d.run = run\n"
            "import sys; from verifier.cli import main; sys.exit(main(['design']))\n")
    cp = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                        text=True, timeout=300)
    assert cp.returncode == 0, cp.stderr
    lines = cp.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning: RuntimeWarning: overflow"), lines
    assert "(and 1 more)" in lines[0]


REQ = ("id: r\ntitle: t\n{extra}scenario:\n  duration: 1 s\nrequirements:\n  - id: up\n"
       "    text: t\n    no_event: {{signal: plant.fallen}}\n")


@pytest.mark.parametrize("system, fragment", [
    ("/dev/zero", "/dev/zero: not a regular file"),
    ("empty.ssp", "no file 'SystemStructure.ssd' in the package"),
    ("notzip.ssp", "not an SSP package (zip)"),
])
def test_unreadable_system_points_at_the_system_line(tmp_path, system, fragment):
    import zipfile
    with zipfile.ZipFile(tmp_path / "empty.ssp", "w") as zf:
        zf.writestr("other.txt", "x")
    (tmp_path / "notzip.ssp").write_text("not a zip")
    req = tmp_path / "r.yaml"
    req.write_text(REQ.format(extra=f"system: {system}\n"))
    rc, err = _cli(tmp_path, str(req), "--out", "out")
    assert rc == 2 and err.startswith(f"error: {req}:3: system: cannot use the system: "), err
    assert fragment in err and len(err.splitlines()) == 1


def test_unsolvable_design_names_the_design_field(tmp_path):
    req = tmp_path / "r.yaml"
    req.write_text(REQ.format(extra="design:\n  period: 1e6 s\n"))
    rc, err = _cli(tmp_path, str(req), "--out", "out")
    assert rc == 2 and err.startswith(f"error: {req}:3: design: the controller design fails")
    rc, err = _cli(tmp_path, "design", "--period", "1e6 s")
    assert rc == 2 and "--period: the controller design fails" in err
