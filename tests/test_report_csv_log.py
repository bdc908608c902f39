"""CSV logs from another tool (units declared in the requirement file) and report
determinism."""

import json

import numpy as np
import pytest
from junitparser import JUnitXml

from verifier.cli import main

REQ = """id: csv_tracking
title: Sine tracking on a CSV log
source: paper §II
scenario:
  duration: 20 s
  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}
csv:
  time: {column: time_ms, unit: ms}
  signals:
    plant.x_t: {column: x_cm, unit: cm}
    scenario.x_ref: {column: xref, unit: m}
    plant.gearbox_speed_rpm: {column: w, unit: rad/s}
requirements:
  - id: track
    text: follows the setpoint within ±10 cm with 1 s lag
    source: paper §II
    tracks: {signal: plant.x_t, reference: scenario.x_ref, tolerance: 10 cm, lag: 1 s}
  - id: speed
    text: wheel speed below 110 rpm
    source: paper §IV-D
    always: {signal: plant.gearbox_speed_rpm, abs: true, below: 110 rpm}
"""


def write_csv(path, offset_cm):
    t = np.arange(20001) * 1e-3
    r = 0.5 * np.sin(2 * np.pi * t / 15)
    x = 100 * r + offset_cm
    w = 10.0 * np.cos(t)                      # rad/s: 95.49 rpm peak
    with open(path, "w") as f:
        f.write("time_ms,x_cm,xref,w\n")
        for row in zip((t * 1e3).tolist(), x.tolist(), r.tolist(), w.tolist()):
            f.write(",".join(repr(v) for v in row) + "\n")


@pytest.mark.parametrize("offset, rc", [(9.5, 0), (10.5, 1)])
def test_csv_log_units_are_converted(tmp_path, offset, rc):
    req = tmp_path / "csv.yaml"
    req.write_text(REQ, encoding="utf-8")
    write_csv(tmp_path / "run.csv", offset)
    assert main([str(req), "--log", str(tmp_path / "run.csv"), "--out", str(tmp_path / "o")]) == rc
    res = json.loads((tmp_path / "o" / "results.json").read_text())
    track, speed = res["requirements"]
    # an offset on a sine is seen in full at the crests: margin = 10 cm - offset
    assert track["margin"] == pytest.approx(10.0 - offset, abs=1e-9)
    # 10 rad/s = 95.493 rpm: margin in the requirement's unit
    assert speed["unit"] == "rpm"
    assert speed["margin"] == pytest.approx(110 - 10 * 60 / (2 * np.pi), abs=1e-9)
    assert res["mode"] == "log"


def test_csv_without_csv_block_is_input_error(tmp_path, capsys):
    req = tmp_path / "csv.yaml"
    text = REQ[:REQ.index("csv:")] + REQ[REQ.index("requirements:"):]
    req.write_text(text, encoding="utf-8")
    write_csv(tmp_path / "run.csv", 0.0)
    assert main([str(req), "--log", str(tmp_path / "run.csv")]) == 2
    assert "csv:" in capsys.readouterr().err


def test_csv_missing_column_names_the_column(tmp_path, capsys):
    req = tmp_path / "csv.yaml"
    req.write_text(REQ.replace("column: x_cm", "column: x_mm"), encoding="utf-8")
    write_csv(tmp_path / "run.csv", 0.0)
    assert main([str(req), "--log", str(tmp_path / "run.csv")]) == 2
    err = capsys.readouterr().err
    assert "no column 'x_mm'" in err and "did you mean 'x_cm'" in err


def test_reports_are_deterministic(tmp_path, monkeypatch):
    # the reports' date, host and wall times are fixed by SOURCE_DATE_EPOCH
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    req = tmp_path / "csv.yaml"
    req.write_text(REQ, encoding="utf-8")
    write_csv(tmp_path / "run.csv", 10.5)
    outs = []
    for k in range(2):
        out = tmp_path / f"o{k}"
        assert main([str(req), "--log", str(tmp_path / "run.csv"), "--out", str(out)]) == 1
        outs.append(out)
    for name in ("results.json", "junit.xml", "report.md", "index.html"):
        assert (outs[0] / name).read_bytes() == (outs[1] / name).read_bytes(), name
    suite = next(iter(JUnitXml.fromfile(str(outs[0] / "junit.xml"))))
    assert suite.tests == 2 and suite.failures == 1


def _csv_with(path, cell_row, column, text):
    """The CSV of write_csv with the cell in data row ``cell_row`` of ``column`` replaced."""
    write_csv(path, 0.0)
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    cells = lines[cell_row].split(",")
    cells[header.index(column)] = text
    lines[cell_row] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize("text", ["nan", "inf", "-Infinity"])
def test_csv_non_finite_cell_is_input_error_at_its_line(tmp_path, capsys, text):
    req = tmp_path / "csv.yaml"
    req.write_text(REQ, encoding="utf-8")
    log = tmp_path / "run.csv"
    _csv_with(log, 1234, "x_cm", text)       # line 1235 of the file (line 1: header)
    assert main([str(req), "--log", str(log), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith(f"error: {log}:1235:") and "column 'x_cm'" in err[0]
    assert text in err[0]


def test_csv_duplicate_column_names_is_input_error(tmp_path, capsys):
    req = tmp_path / "csv.yaml"
    req.write_text(REQ, encoding="utf-8")
    log = tmp_path / "run.csv"
    write_csv(log, 0.0)
    text = log.read_text()
    log.write_text(text.replace("time_ms,x_cm,xref,w", "time_ms,x_cm,xref,x_cm", 1))
    assert main([str(req), "--log", str(log), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: {log}:1: column name 'x_cm' appears twice (columns 2 and 4)"]


def test_csv_with_a_byte_order_mark_reads_like_without(tmp_path):
    # spreadsheet exports start with U+FEFF; the time column must still be found
    req = tmp_path / "csv.yaml"
    req.write_text(REQ, encoding="utf-8")
    write_csv(tmp_path / "run.csv", 0.0)
    plain = (tmp_path / "run.csv").read_text(encoding="utf-8")
    (tmp_path / "bom.csv").write_text(plain, encoding="utf-8-sig")
    assert main([str(req), "--log", str(tmp_path / "run.csv"), "--out", str(tmp_path / "a")]) == 0
    assert main([str(req), "--log", str(tmp_path / "bom.csv"), "--out", str(tmp_path / "b")]) == 0
