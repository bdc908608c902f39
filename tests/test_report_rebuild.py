"""``verify report results.json`` renders index.html, report.md and junit.xml again from the
results.json and the figure files a verification wrote, byte for byte, in another process;
bad, missing or altered input is one located line and exit code 2."""

from __future__ import annotations

import ast
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from verifier.cli import main
from verifier.report import results
from verifier.requirements import expect

RENDERED = ("index.html", "report.md", "junit.xml")

SWEEP = """id: rebuild
title: Reports rebuilt from results.json
description: A tilt the controller recovers from, over two initial tilts.
source: paper §V-B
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
    show: [plant.x_t]
  - id: tilt-tight
    text: tilt below 1.5 deg (fails at the 2 deg start)
    source: test
    always: {signal: plant.theta, abs: true, below: 1.5 deg}
"""

CAMPAIGN = """id: rebuild_campaign
title: Campaign reports rebuilt from results.json
source: test
scenario:
  duration: 0.4 s
  setpoint: {kind: constant, value: 0 m}
  push: {time: 0.1 s, force: 2 N, duration: 0.1 s}
campaign:
  samples: 4
  sampler: sobol
  seed: 3
  vary:
    push.force: {uniform: {low: 0.5 N, high: 4 N}}
  pass_probability: 0.5
  confidence: 0.9
requirements:
  - id: upright
    text: The vehicle does not fall.
    no_event: {signal: plant.fallen}
  - id: tilt
    text: tilt below 10 deg
    always: {signal: plant.theta, abs: true, below: 10 deg}
"""


def _verify(tmp: Path, text: str, *extra: str) -> Path:
    req = tmp / "file.yaml"
    req.write_text(text, encoding="utf-8")
    out = tmp / "out"
    main([str(req), "--out", str(out), "--jobs", "1", *extra])
    return out


def _report(*args: str) -> subprocess.CompletedProcess:
    """``verify report`` in a process of its own (nothing shared with the verification)."""
    return subprocess.run([sys.executable, "-m", "verifier.cli", "report", *args],
                          capture_output=True, text=True)


@pytest.fixture(scope="module")
def swept(tmp_path_factory) -> Path:
    return _verify(tmp_path_factory.mktemp("swept"), SWEEP)


def _rebuilt_equal(out: Path, tmp: Path) -> None:
    written = {n: (out / n).read_bytes() for n in RENDERED}
    for n in RENDERED:
        (out / n).unlink()
    cp = _report(str(out / "results.json"))
    assert cp.returncode == 0, cp.stdout + cp.stderr
    for n in RENDERED:
        assert (out / n).read_bytes() == written[n], n
    # and into another folder, the figures read from beside results.json
    cp = _report(str(out / "results.json"), "-o", str(tmp / "elsewhere"))
    assert cp.returncode == 0, cp.stdout + cp.stderr
    for n in RENDERED:
        assert (tmp / "elsewhere" / n).read_bytes() == written[n], n


def test_a_sweep_file_s_reports_are_rebuilt_byte_identically(swept, tmp_path):
    res = json.loads((swept / "results.json").read_text())
    assert res["verdict"] == "fail"   # tilt-tight fails at the 2 deg start: a failure case
    figs = res["figures"]
    # one figure per requirement, the shown signal, the sweep overlays of plant.theta and
    # of the shown plant.x_t: each a file beside results.json
    assert set(figs["requirement"]) == {"tilt", "tilt-tight"} and set(figs["shown"]) == {"tilt"}
    assert [s["signal"] for s in figs["sweep"]] == ["plant.theta", "plant.x_t"]
    for f in [*figs["requirement"].values(), *figs["shown"].values(), *figs["sweep"]]:
        assert (swept / f["file"]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    page = (swept / "index.html").read_text()
    # 2 requirements + 1 shown + 2 sweep overlays + the margin against the swept value
    assert page.count("data:image/png;base64,") == 6
    assert "A tilt the controller recovers from" in page
    _rebuilt_equal(swept, tmp_path)


def test_a_campaign_file_s_reports_are_rebuilt_byte_identically(tmp_path):
    out = _verify(tmp_path, CAMPAIGN)
    res = json.loads((out / "results.json").read_text())
    assert res["campaign"]["samples"] == 4
    assert "Campaign" in (out / "report.md").read_text()
    _rebuilt_equal(out, tmp_path)


def test_the_summary_of_a_folder_is_rebuilt_byte_identically(tmp_path):
    folder = tmp_path / "files"
    folder.mkdir()
    for name, limit in (("loose", "20 deg"), ("tight", "0.5 deg")):
        (folder / f"{name}.yaml").write_text(
            f"id: {name}\ntitle: tilt below {limit}\nsource: test\nscenario:\n"
            "  duration: 0.2 s\n  setpoint: {kind: constant, value: 0 m}\n"
            "  initial_state: {theta: 1 deg}\nrequirements:\n  - id: tilt\n"
            f"    text: tilt below {limit}\n    source: test\n"
            f"    always: {{signal: plant.theta, abs: true, below: {limit}}}\n")
    out = tmp_path / "out"
    assert main([str(folder), "--out", str(out), "--jobs", "1"]) == 1   # tight fails
    summary = json.loads((out / "results.json").read_text())
    assert summary["links"] == {str(folder / "loose.yaml"): "loose/index.html",
                                str(folder / "tight.yaml"): "tight/index.html"}
    _rebuilt_equal(out, tmp_path)
    _rebuilt_equal(out / "tight", tmp_path / "tight")


def _copy(swept: Path, tmp: Path) -> Path:
    out = tmp / "copy"
    shutil.copytree(swept, out, ignore=shutil.ignore_patterns("runs"))
    return out


def _fails(path: Path, *expected: str) -> str:
    cp = _report(str(path))
    assert cp.returncode == 2, cp.stdout + cp.stderr
    err = cp.stderr.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    for text in expected:
        assert text in err, err
    return err


def _line_of(text: str, needle: str) -> int:
    return text[:text.index(needle)].count("\n") + 1


def test_missing_and_non_json_results_are_located_errors(tmp_path):
    _fails(tmp_path / "results.json", f"{tmp_path / 'results.json'}: no such results file")
    bad = tmp_path / "bad.json"
    bad.write_text('{\n  "schema": "balance-verifier/results/1",\n  "file": oops\n}\n')
    _fails(bad, f"{bad}:3: not valid JSON")
    other = tmp_path / "other.json"
    other.write_text('{\n  "schema": "something/else/1"\n}\n')
    _fails(other, f"{other}:2: schema: not a results file of this tool")


def test_a_field_of_the_wrong_type_is_located(swept, tmp_path):
    out = _copy(swept, tmp_path)
    text = (out / "results.json").read_text()
    res = json.loads(text)
    res["requirements"][1]["margin"] = "large"
    text = json.dumps(res, indent=2)
    (out / "results.json").write_text(text)
    line = _line_of(text, '"margin": "large"')
    _fails(out / "results.json", f"results.json:{line}: requirements.1.margin:", "'large'")


def test_an_edited_verdict_is_refused(swept, tmp_path):
    out = _copy(swept, tmp_path)
    res = json.loads((out / "results.json").read_text())
    res["passed"] = True          # tilt-tight still failed
    text = json.dumps(res, indent=2)
    (out / "results.json").write_text(text)
    line = _line_of(text, '"passed": true')
    _fails(out / "results.json", f"results.json:{line}: passed:",
           "requirement 'tilt-tight' failed")


def test_results_written_before_the_figure_files_still_render(swept, tmp_path):
    out = _copy(swept, tmp_path)
    res = json.loads((out / "results.json").read_text())
    del res["figures"]
    (out / "results.json").write_text(json.dumps(res, indent=2))
    cp = _report(str(out / "results.json"))
    assert cp.returncode == 0 and "names no figure files" in cp.stderr, cp.stderr
    page = (out / "index.html").read_text()
    # only the margin against the swept value, drawn from results.json's own numbers
    assert page.count("data:image/png;base64,") == 1
    assert (out / "report.md").read_bytes() == (swept / "report.md").read_bytes()


def test_a_missing_or_altered_figure_is_refused(swept, tmp_path):
    out = _copy(swept, tmp_path)
    res = json.loads((out / "results.json").read_text())
    fig = out / res["figures"]["requirement"]["tilt"]["file"]
    fig.write_bytes(fig.read_bytes() + b"\0")
    _fails(out / "results.json", "figures.requirement.tilt:", "SHA-256 differs")
    fig.unlink()
    _fails(out / "results.json", "figures.requirement.tilt:", "cannot be read")


def test_the_renderers_import_neither_the_requirements_nor_the_master():
    # they read everything from results.json, verdict words included: the words they know
    # are the ones the classifier writes
    assert results.VERDICTS == (expect.PASS, expect.FAIL, expect.XFAIL, expect.XPASS)
    report = Path(results.__file__).parent
    for name in ("html", "markdown", "junit", "campaign", "falsification", "render",
                 "results_file", "figures"):
        tree = ast.parse((report / f"{name}.py").read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                target = "." * node.level + (node.module or "")
            elif isinstance(node, ast.Import):
                target = ",".join(a.name for a in node.names)
            else:
                continue
            assert "requirements" not in target and "master" not in target, (name, target)
