"""Two identical verifications into the same --out, each in its own process, give
byte-identical results.json, report.md, junit.xml and index.html (with SOURCE_DATE_EPOCH
set, which fixes the reports' date, host and wall times).

The logs themselves differ (their wall-clock record); the reports identify them by the
SHA-256 of the log without that record, checked here against the record's offset and length
as the ``mcap`` library reads them from the file's metadata index.
"""

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from mcap.reader import make_reader

from verifier.report.results import CONTENT_LABEL
from verifier.requirements.digest import log_content_sha256, sha256_of

REQ = """id: rerun
title: Rerun gives the same reports
source: paper §II
scenario:
  duration: 0.5 s
  setpoint: {kind: constant, value: 0 m}
  initial_state: {theta: 2 deg}
sweep:
  initial_state.theta: {from: 1 deg, to: 2 deg, step: 1 deg}
requirements:
  - id: tilt
    text: tilt below 5 deg
    source: paper §V-B
    always: {signal: plant.theta, abs: true, below: 5 deg}
"""

REPORTS = ("results.json", "report.md", "junit.xml", "index.html")


def _verify(req: Path, out: Path, cwd: Path) -> None:
    code = "import sys; from verifier.cli import main; sys.exit(main(sys.argv[1:]))"
    # the reports' date, host and wall times are fixed by SOURCE_DATE_EPOCH
    env = {**os.environ, "SOURCE_DATE_EPOCH": "1700000000"}
    proc = subprocess.run([sys.executable, "-c", code, str(req), "--out", str(out),
                           "--jobs", "1"], cwd=cwd, capture_output=True, text=True, env=env)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def _without_wallclock(path: Path) -> str:
    """Independent digest: cut the record the metadata index locates."""
    data = path.read_bytes()
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    index = [m for m in summary.metadata_indexes if m.name == "wallclock"]
    assert len(index) == 1
    start, length = index[0].offset, index[0].length
    return hashlib.sha256(data[:start] + data[start + length:]).hexdigest()


@pytest.mark.slow
def test_two_runs_give_byte_identical_reports(tmp_path):
    req = tmp_path / "rerun.yaml"
    req.write_text(REQ, encoding="utf-8")
    out = tmp_path / "out"
    saved, logs = [], []
    for k in range(2):
        _verify(req, out, tmp_path)
        saved.append({name: (out / name).read_bytes() for name in REPORTS})
        log = out / "runs" / "nominal.mcap"
        logs.append((log.read_bytes(), sha256_of(log), log_content_sha256(log),
                     _without_wallclock(log), (out / "runs" / "SHA256SUMS").read_text()))
    for name in REPORTS:
        assert saved[0][name] == saved[1][name], name
    (b0, file0, content0, indep0, sums0), (b1, file1, content1, indep1, sums1) = logs
    # the logs differ in their wall-clock record only, so the file hashes differ ...
    assert b0 != b1 and file0 != file1
    # ... and the content digest does not, and is what the cut-out record gives
    assert content0 == content1 == indep0 == indep1
    res = json.loads(saved[0]["results.json"])
    assert res["log_sha256_without_wallclock"] == content0
    assert all(p["log_sha256_without_wallclock"] for p in res["sweep"]["points"])
    assert res["log_sha256"] is None
    md = saved[0]["report.md"].decode()
    assert f"{CONTENT_LABEL}: `{content0}`" in md
    assert CONTENT_LABEL in saved[0]["index.html"].decode()
    # the whole-file hashes are kept beside the logs, in sha256sum format
    assert f"{file0}  nominal.mcap\n" in sums0 and f"{file1}  nominal.mcap\n" in sums1
    assert len(sums1.splitlines()) == 3     # nominal + 2 sweep points
    check = subprocess.run(["sha256sum", "-c", "SHA256SUMS"], cwd=out / "runs",
                           capture_output=True, text=True)
    assert check.returncode == 0, check.stdout + check.stderr
