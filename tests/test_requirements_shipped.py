"""The main job on the real closed loop: ``verify requirements/sine_tracking.yaml`` exits 0
and writes the four reports (paper §II: ±10 cm with a time tolerance of 1 s)."""

import json
from pathlib import Path

from junitparser import JUnitXml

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
