"""The main job on the real closed loop: ``verify requirements/sine_tracking.yaml`` exits 0
and writes the four reports (paper §II: ±10 cm with a time tolerance of 1 s)."""

import json
import socket
import time
from datetime import datetime, timezone
from pathlib import Path

import pytest
from junitparser import JUnitXml, xunit2

from verifier.cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_sine_tracking_passes_with_reports(tmp_path, capsys):
    out = tmp_path / "sine_tracking"
    rc = main([str(ROOT / "requirements" / "sine_tracking.yaml"), "--out", str(out)])
    assert rc == 0, capsys.readouterr().out
    for name in ("index.html", "report.md", "junit.xml", "results.json"):
        assert (out / name).is_file()
    res = json.loads((out / "results.json").read_text())
    margins = {r["id"]: r for r in res["requirements"]}
    assert set(margins) == {"tracking", "upright", "wheel-speed"}
    assert margins["tracking"]["unit"] == "cm" and 0 < margins["tracking"]["margin"] <= 10
    assert margins["wheel-speed"]["unit"] == "rpm" and 0 < margins["wheel-speed"]["margin"] < 110
    assert res["run"]["status"] == "completed" and res["run"]["end_time"] == 30.0
    # the log the verdicts come from is kept, with its hash
    log = Path(res["log"])
    assert log.is_file() and len(res["log_sha256_without_wallclock"]) == 64
    assert (log.parent / "SHA256SUMS").is_file()
    xml = JUnitXml.fromfile(str(out / "junit.xml"))
    cases = [c for suite in xml for c in suite]
    assert len(cases) == 3 and all(c.is_passed for c in cases)


def test_junit_carries_what_ci_systems_read(tmp_path, capsys):
    """Read back with junitparser's xunit2 model (the Jenkins / Maven Surefire schema, which
    has test case properties): suite timestamp and hostname, the wall time of the run on
    each case, and properties with id, source, margin, unit, worst time and log."""
    out = tmp_path / "sine_tracking"
    before = datetime.now(timezone.utc).replace(microsecond=0, tzinfo=None)
    t0 = time.perf_counter()
    assert main([str(ROOT / "requirements" / "sine_tracking.yaml"), "--out", str(out)]) == 0
    elapsed = time.perf_counter() - t0
    after = datetime.now(timezone.utc).replace(tzinfo=None)
    res = json.loads((out / "results.json").read_text())
    xml = xunit2.JUnitXml.fromfile(str(out / "junit.xml"))
    [suite] = list(xml)
    assert before <= datetime.fromisoformat(suite.timestamp) <= after
    assert suite.hostname == socket.gethostname()
    cases = {c.name: c for c in suite}
    # the statistics junitparser recomputes from the cases are the ones written
    written = (suite.tests, suite.failures, suite.errors, suite.skipped, suite.time)
    suite.update_statistics()
    assert written[:4] == (suite.tests, suite.failures, suite.errors, suite.skipped) == (3, 0, 0, 0)
    # the suite's time is its one run's, which the three cases share
    assert 0.05 < written[4] < elapsed
    for r in res["requirements"]:
        case = cases[r["id"]]
        # each case was judged on the run, whose wall time it carries
        assert case.time == pytest.approx(written[4], abs=1e-3)
        props = {p.name: p.value for p in case.properties()}
        assert props["requirement"] == r["id"] and props["source"] == r["source"]
        assert props.get("unit", "") == r["unit"] and props["log"] == res["log"]
        assert props["verdict"] == "pass"
        if r["margin"] is not None:
            assert float(props["margin"]) == pytest.approx(r["margin"], rel=1e-5)
            assert float(props["worst_time"]) == pytest.approx(r["worst_time"], rel=1e-5)
    assert float({p.name: p.value for p in cases["tracking"].properties()}["margin"]) > 0
