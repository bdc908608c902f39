"""The reports say when, where and with what a verification ran: date, host, tool version,
git commit of the requirement file, SHA-256 of each FMU, design inputs and gains; and with
SOURCE_DATE_EPOCH those wall-clock parts are fixed."""

import hashlib
import json
import socket
import subprocess
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pytest

from verifier import __version__
from verifier.cli import main
from verifier.design import DesignInputs, design_controller
from verifier.master.run import default_ssp
from verifier.vehicle import load_vehicle

REQ = """id: meta
title: Report metadata
scenario:
  duration: 0.3 s
  setpoint: {kind: constant, value: 0 m}
design:
  x_max: [2 cm, 20 deg, 1.51 cm/s, 1 rpm]
requirements:
  - id: tilt
    text: tilt below 5 deg
    always: {signal: plant.theta, abs: true, below: 5 deg}
"""


def _git(repo, *args):
    return subprocess.run(["git", "-C", str(repo), *args], check=True, capture_output=True,
                          text=True).stdout.strip()


@pytest.fixture
def repo(tmp_path):
    repo = tmp_path / "repo"
    repo.mkdir()
    _git(repo, "init", "-q")
    (repo / "meta.yaml").write_text(REQ, encoding="utf-8")
    _git(repo, "add", "meta.yaml")
    _git(repo, "-c", "user.name=t", "-c", "user.email=t@example.invalid", "commit", "-qm", "req")
    return repo


def test_reports_carry_the_run_metadata(repo, tmp_path, monkeypatch):
    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    commit = _git(repo, "rev-parse", "HEAD")
    before = datetime.now(timezone.utc).replace(microsecond=0, tzinfo=None)
    assert main([str(repo / "meta.yaml"), "--out", str(tmp_path / "o")]) == 0
    res = json.loads((tmp_path / "o" / "results.json").read_text())
    meta, wall = res["metadata"], res["wallclock"]
    assert before <= datetime.fromisoformat(wall["timestamp"]) <= datetime.now(timezone.utc) \
        .replace(tzinfo=None)
    assert wall["hostname"] == socket.gethostname() and wall["runs"]["nominal"] > 0
    assert meta["tool_version"] == __version__
    assert meta["git_commit"] == commit and meta["git_modified"] is False
    # the FMUs' SHA-256, computed here from the files the run used
    build = Path(default_ssp()).parent
    for inst, model in (("plant", "Plant"), ("controller", "Controller"),
                        ("sensors", "Sensors"), ("scenario", "Scenario")):
        digest = hashlib.sha256((build / f"{model}.fmu").read_bytes()).hexdigest()
        assert meta["fmu_sha256"][inst] == digest
    # the gains of the file's design, derived here independently of the run
    design = design_controller(load_vehicle(),
                               DesignInputs(x_max=(0.02, np.radians(20), 0.0151,
                                                   2 * np.pi / 60)))
    K = np.asarray(design.K, dtype=float).reshape(4)
    for j in range(4):
        value = float(meta["gains"][f"controller.K_{j + 1}"].split()[0])
        assert value == pytest.approx(K[j], rel=1e-5)
    assert meta["design_inputs"]["x_max"].startswith("0.02 m, 0.349066 rad")
    md = (tmp_path / "o" / "report.md").read_text()
    assert commit in md and socket.gethostname() in md and "controller.K_1" in md
    html = (tmp_path / "o" / "index.html").read_text()
    assert commit in html and meta["fmu_sha256"]["plant"] in html

    # a change to the file after the commit is said
    (repo / "meta.yaml").write_text(REQ.replace("5 deg", "6 deg"), encoding="utf-8")
    assert main([str(repo / "meta.yaml"), "--out", str(tmp_path / "o2")]) == 0
    res2 = json.loads((tmp_path / "o2" / "results.json").read_text())
    assert res2["metadata"]["git_commit"] == commit and res2["metadata"]["git_modified"] is True


def test_outside_a_repository_there_is_no_commit(tmp_path, monkeypatch):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    monkeypatch.setenv("GIT_CEILING_DIRECTORIES", str(tmp_path))
    (tmp_path / "meta.yaml").write_text(REQ, encoding="utf-8")
    assert main([str(tmp_path / "meta.yaml"), "--out", str(tmp_path / "o")]) == 0
    res = json.loads((tmp_path / "o" / "results.json").read_text())
    assert res["metadata"]["git_commit"] is None
    # SOURCE_DATE_EPOCH fixes the date (1700000000 s = 2023-11-14T22:13:20 UTC) and drops
    # the host and the wall times, so reruns give the same bytes
    assert res["wallclock"] == {"timestamp": "2023-11-14T22:13:20", "hostname": None,
                                "runs": {"nominal": 0.0}, "search": 0.0}
    junit = (tmp_path / "o" / "junit.xml").read_text()
    assert 'timestamp="2023-11-14T22:13:20"' in junit and "hostname" not in junit


def test_a_bad_source_date_epoch_is_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "yesterday")
    (tmp_path / "meta.yaml").write_text(REQ, encoding="utf-8")
    assert main([str(tmp_path / "meta.yaml"), "--out", str(tmp_path / "o")]) == 2
    assert "SOURCE_DATE_EPOCH must be an integer" in capsys.readouterr().err
