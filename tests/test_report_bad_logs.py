"""Broken inputs around a recorded log give one clear line and exit 2: a truncated or
damaged MCAP file, a --log path under a file, an --out that is a file; and a non-finite
sample never shows up as a made-up margin."""

import json
import math

import numpy as np
import pytest
from mcap.reader import make_reader

from test_report_doctored_log import REQ, write_log
from test_requirements_sweep_search import REQ as TILT, fake_simulate, stand_in  # noqa: F401
from verifier.cli import main
from verifier.log.data import Signal
from verifier.requirements import single_run


@pytest.fixture
def recorded(tmp_path):
    req = tmp_path / "doctored.yaml"
    req.write_text(REQ, encoding="utf-8")
    log = tmp_path / "run.mcap"
    write_log(log, REQ, spike=0.0)
    return req, log


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


@pytest.mark.parametrize("keep", [20_000, 0.5])
def test_truncated_mcap_is_reported_as_truncated(tmp_path, recorded, capsys, keep):
    req, log = recorded
    data = log.read_bytes()
    n = keep if isinstance(keep, int) else int(len(data) * keep)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:n])
    assert main([str(req), "--log", str(cut), "--out", str(tmp_path / "o")]) == 2
    line = _one_error_line(capsys)
    assert line.startswith(f"error: {cut}: truncated or corrupt log")
    assert "unknown signal" not in line


def test_damaged_chunk_is_reported_as_corrupt(tmp_path, recorded, capsys):
    req, log = recorded
    data = bytearray(log.read_bytes())
    with open(log, "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    first = chunks[len(chunks) // 2]        # inside a chunk's compressed records
    mid = first.chunk_start_offset + first.chunk_length // 2
    data[mid:mid + 16] = bytes(16)
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    assert main([str(req), "--log", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "truncated or corrupt log" in _one_error_line(capsys)


def test_log_path_under_a_file(tmp_path, recorded, capsys):
    req, _ = recorded
    (tmp_path / "afile").write_text("x")
    assert main([str(req), "--log", str(tmp_path / "afile" / "x.mcap")]) == 2
    line = _one_error_line(capsys)
    assert f"'{tmp_path / 'afile'}' is a file, not a folder" in line


def test_out_is_an_existing_file(tmp_path, recorded, capsys):
    req, log = recorded
    out = tmp_path / "taken"
    out.write_text("x")
    assert main([str(req), "--log", str(log), "--out", str(out)]) == 2
    assert _one_error_line(capsys) == (f"error: {out}: --out: the report folder is an "
                                       "existing file, not a folder")
    assert out.read_text() == "x"
    assert main([str(req), "--log", str(log), "--out", str(out / "sub")]) == 2
    assert "a file, not a folder" in _one_error_line(capsys)


def test_non_finite_sample_fails_without_a_margin(tmp_path, stand_in, monkeypatch,  # noqa: F811
                                                  capsys):
    t_nan = 1.234

    def nan_run(rf, scenario, log_path, ssp=None):
        run = fake_simulate(rf, scenario, log_path, ssp)
        s = run.signals["plant.theta"]
        values = np.array(s.values, dtype=float)
        values[int(round(t_nan / scenario.step))] = math.nan   # the FMU returned NaN
        run.signals["plant.theta"] = Signal(s.t, values, s.unit)
        return run

    monkeypatch.setattr(single_run, "simulate_scenario", nan_run)
    path = tmp_path / "tilt.yaml"
    text = TILT[:TILT.index("sweep:")] + TILT[TILT.index("requirements:"):]
    path.write_text(text.replace("within: 2 s}", "within: 2 s}\n  - id: small\n"
                                 "    text: tilt below 15 deg\n    source: x\n"
                                 "    always: {signal: plant.theta, abs: true, below: 15 deg}"),
                    encoding="utf-8")
    assert main([str(path), "--out", str(tmp_path / "o"), "--jobs", "1"]) == 1
    out = capsys.readouterr().out
    assert "e+308" not in out and "inf" not in out
    res = json.loads((tmp_path / "o" / "results.json").read_text())
    small = next(r for r in res["requirements"] if r["id"] == "small")
    assert not small["passed"] and small["margin"] is None
    assert "non-finite" in small["message"] and "1.2340 s" in small["message"]
    for name in ("results.json", "report.md", "index.html", "junit.xml"):
        assert "e+308" not in (tmp_path / "o" / name).read_text(), name
