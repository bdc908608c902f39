"""Logs are reproducible across processes and machines: no path of the machine or of a
temporary folder in any record but ``wallclock``, and the default FMUs come from one cache
folder keyed by their sources, built atomically even when processes race."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from verifier.fmubuild.builder import FMUS_DIR
from verifier.system import default_system
from verifier.system.default_system import SSP_NAME

SCENARIO = """scenario:
  duration: 0.2 s
  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}
  push: {time: 0.05 s, force: 2 N, duration: 0.05 s}
"""


def _wallclock_span(data: bytes) -> tuple[int, int]:
    start = data.index(b"wallclock")
    return start, data.index(b"elapsed_s", start) + 60


@pytest.mark.slow
def test_two_processes_write_identical_logs(tmp_path):
    cache = tmp_path / "cache"
    procs = []
    for name in ("a", "b"):
        work = tmp_path / name / "deeper" if name == "b" else tmp_path / name
        work.mkdir(parents=True)
        (work / "s.yaml").write_text(SCENARIO)
        env = dict(os.environ, XDG_CACHE_HOME=str(cache))
        # started together: both may build the default FMUs into the same cache folder
        procs.append((work, subprocess.Popen(
            [sys.executable, "-m", "verifier.cli", "simulate", str(work / "s.yaml"),
             "--log", "run.mcap"], cwd=work, env=env, stdout=subprocess.PIPE,
            stderr=subprocess.PIPE, text=True)))
    logs = []
    for work, p in procs:
        out, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
        logs.append((work / "run.mcap").read_bytes())
    a, b = logs
    assert len(a) == len(b)
    diff = [i for i in range(len(a)) if a[i] != b[i]]
    start, end = _wallclock_span(a)
    assert not diff or (start < diff[0] and diff[-1] < end)
    # no path of this machine outside the wallclock record (metadata records are not
    # compressed, so a path would appear verbatim)
    outside = a[:start] + a[end:]
    for path in (tmp_path, cache, Path.home()):
        assert str(path).encode() not in outside
    if not (FMUS_DIR / "build" / SSP_NAME).is_file():
        # the default system came from the cache: one folder, nothing half-built left
        # (and the compiled stepping kernel and the log's record fill: one folder each
        # holding only the library; and the FMU crash handler's library, built there too:
        # crash-<key>.so)
        entries = sorted(p.name for p in (cache / "balance-verifier").iterdir()
                         if not (p.name.startswith("crash-") and p.name.endswith(".so")))
        assert len(entries) == 3 and entries[0].startswith("fmus-"), entries
        assert entries[1].startswith("kernel-") and entries[2].startswith("records-"), entries
        assert (cache / "balance-verifier" / entries[0] / SSP_NAME).is_file()
        for folder, lib in ((entries[1], "vkernel.so"), (entries[2], "vrecords.so")):
            built = [p.name for p in (cache / "balance-verifier" / folder).iterdir()]
            assert built == [lib], built


def test_cache_build_is_atomic_when_another_process_wins(tmp_path, monkeypatch):
    """The rename race: while this process builds, another finishes the same folder first.
    This one must use the winner's folder and leave no temporary folder behind."""
    root = tmp_path / "cache"
    key = "0123456789abcdef" + "0" * 48
    monkeypatch.setattr(default_system, "build_key", lambda: key)
    final = root / f"fmus-{key[:16]}"
    calls = []

    def build_into(folder):
        calls.append(folder)
        (Path(folder) / SSP_NAME).write_text("mine")
        # the other process renames its complete folder into place meanwhile
        other = root / ".other"
        other.mkdir()
        (other / SSP_NAME).write_text("winner")
        os.rename(other, final)
        return Path(folder) / SSP_NAME

    monkeypatch.setattr(default_system, "build_into", build_into)
    ssp = default_system.cached_ssp(root)
    assert ssp == final / SSP_NAME and ssp.read_text() == "winner"
    assert sorted(p.name for p in root.iterdir()) == [final.name]
    assert not calls[0].exists()
    # a second call finds the folder and builds nothing
    assert default_system.cached_ssp(root) == ssp and len(calls) == 1


def test_cache_key_follows_the_sources(monkeypatch, tmp_path):
    key = default_system.build_key()
    assert key == default_system.build_key() and len(key) == 64
    # another C compiler is another build
    fake = tmp_path / "othercc"
    fake.write_text("#!/bin/sh\n")
    fake.chmod(0o755)
    monkeypatch.setenv("CC", str(fake))
    assert default_system.build_key() != key


def test_cache_root_follows_xdg(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert default_system.cache_root() == tmp_path / "balance-verifier"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert default_system.cache_root() == Path.home() / ".cache" / "balance-verifier"
