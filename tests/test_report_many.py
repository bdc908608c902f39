"""A file of many requirements: every requirement is judged and listed, only the page's
figure budget is drawn (the failing requirements first), the page says which are left out,
and the reports are rebuilt from results.json byte for byte."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from verifier.cli import main
from verifier.report import figures

N = 200
FAILING = {i for i in range(N) if i % 37 == 5}   # 5, 42, 79, 116, 153, 190


def _text() -> str:
    lines = ["id: many", "title: many requirements on one run", "scenario:", "  duration: 0.5 s",
             "  setpoint: {kind: constant, value: 0 m}", "  initial_state: {theta: 2 deg}",
             "requirements:"]
    for i in range(N):
        # the run starts at a 2 deg tilt: |theta| below 1 deg fails at t = 0 whatever the
        # controller does; the others have room (the controller only brings the tilt back)
        below = "1 deg" if i in FAILING else f"{10 + i} deg"
        lines += [f"  - id: r{i}", f"    text: tilt below {below}",
                  f"    always: {{signal: plant.theta, abs: true, below: {below}}}"]
    return "\n".join(lines) + "\n"


def test_many_requirements_are_all_judged_and_the_figure_budget_is_said(tmp_path, monkeypatch):
    monkeypatch.setattr(figures, "MAX_FIGURES", 8)
    req = tmp_path / "many.yaml"
    req.write_text(_text(), encoding="utf-8")
    out = tmp_path / "out"
    assert main([str(req), "--out", str(out), "--jobs", "1"]) == 1
    res = json.loads((out / "results.json").read_text())
    reqs = res["requirements"]
    assert [r["id"] for r in reqs] == [f"r{i}" for i in range(N)]
    assert {i for i, r in enumerate(reqs) if not r["passed"]} == FAILING
    # one signal, one run: the peak |theta| (bound - margin) is the same for every passing
    # requirement, in degrees, and at least the 2 deg it starts from
    peaks = [10 + i - r["margin"] for i, r in enumerate(reqs) if i not in FAILING]
    assert max(peaks) - min(peaks) < 1e-9 and peaks[0] >= 2.0
    for i in FAILING:
        assert reqs[i]["margin"] == pytest.approx(1.0 - peaks[0], abs=1e-9)
    # the budget: the 6 failing ones, then the first 2 passing ones in file order
    drawn = [rid for rid, f in res["figures"]["requirement"].items() if f is not None]
    assert drawn == ["r0", "r1", "r5", "r42", "r79", "r116", "r153", "r190"]
    assert res["figures"]["omitted"] == [f"r{i}" for i in range(N) if f"r{i}" not in drawn]
    assert len(list((out / "figures").glob("*.png"))) == 8
    page = (out / "index.html").read_text()
    assert page.count("data:image/png;base64,") == 8
    assert f"Figures are drawn for 8 of the {N} requirements" in page
    assert page.count("no figure: beyond the page's figure budget") == N - 8
    # rebuilt from results.json and the figure files alone, in another process
    written = {n: (out / n).read_bytes() for n in ("index.html", "report.md", "junit.xml")}
    cp = subprocess.run([sys.executable, "-m", "verifier.cli", "report",
                         str(out / "results.json"), "-o", str(tmp_path / "again")],
                        capture_output=True, text=True)
    assert cp.returncode == 0, cp.stdout + cp.stderr
    for name, data in written.items():
        assert (tmp_path / "again" / name).read_bytes() == data, name
