"""A log doctored to violate the tracking tolerance at a known time gives exit 1, and the
reports (HTML, Markdown, JUnit, JSON) name that time.

The MCAP file is written here with the ``mcap`` library directly, in the layout of the
project's logger (one JSON channel per component, JSON Schema with units, a ``scenario``
metadata record holding the scenario text, a ``run`` record with the step, scheme and seed,
a ``parameters`` record with the FMU parameter values the master set), not with the
project's writer.
"""

import json
import math

import numpy as np
import pytest
from junitparser import JUnitXml
from mcap.writer import Writer

from verifier.cli import main

REQ = """id: doctored
title: Sine tracking on a recorded log
source: paper §II
scenario:
  duration: 10 s
  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}
requirements:
  - id: track
    text: follows the setpoint within ±10 cm with a time tolerance of 1 s
    source: paper §II
    tracks: {signal: plant.x_t, reference: scenario.x_ref, tolerance: 10 cm, lag: 1 s}
  - id: upright
    text: stays upright all along
    source: paper §II
    no_event: {signal: plant.fallen}
  - id: tilt
    text: tilt below 20 deg
    source: paper §V-B
    always: {signal: plant.theta, abs: true, below: 20 deg}
"""

T_BAD = 6.123   # the doctored sample
H = 1e-3


def _schema(component, props):
    p = {"t": {"type": "number", "unit": "s"}}
    p.update(props)
    return json.dumps({"$schema": "https://json-schema.org/draft/2020-12/schema",
                       "title": component, "type": "object", "properties": p}).encode()


#: what the master sets on the FMUs for REQ's scenario (sine setpoint, code 2; no push;
#: noise seed 1), as the logger records it (repr of each value)
PARAMETERS = {"scenario.setpoint_kind": "2", "scenario.amplitude": "0.5",
              "scenario.period": "15.0", "scenario.offset": "0.0", "scenario.phase": "0.0",
              "scenario.push_time": "0.0", "scenario.push_amplitude": "0.0",
              "scenario.push_duration": "0.0", "sensors.seed": "1"}
RUN = {"scheme": "gauss-seidel", "step_s": "0.001", "start_s": "0.0", "stop_s": "10.0",
       "seed": "1"}


def write_log(path, scenario_text, *, spike=0.3, duration=10.0, parameters=None, run=None):
    t = np.round(np.arange(int(round(duration / H)) + 1) * H, 9)
    x_ref = 0.5 * np.sin(2 * math.pi * t / 15.0)
    x_t = 0.5 * np.sin(2 * math.pi * (t - 0.4) / 15.0)      # 0.4 s late: inside the lag
    k = int(round(T_BAD / H))
    x_t[k] += spike                                           # the doctored sample
    theta = 0.05 * np.sin(t)
    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="balance-verifier")
        sp = w.register_schema("verifier.plant", "jsonschema", _schema("plant", {
            "x_t": {"type": ["number", "null"], "unit": "m"},
            "theta": {"type": ["number", "null"], "unit": "rad"},
            "fallen": {"type": "boolean"}}))
        ss = w.register_schema("verifier.scenario", "jsonschema", _schema("scenario", {
            "x_ref": {"type": ["number", "null"], "unit": "m"}}))
        cp = w.register_channel("/plant", "json", sp)
        cs = w.register_channel("/scenario", "json", ss)
        for i, ti in enumerate(t.tolist()):
            ns = round(ti * 1e9)
            w.add_message(cp, ns, json.dumps({"t": ti, "x_t": float(x_t[i]),
                                              "theta": float(theta[i]), "fallen": False}).encode(),
                          ns)
            w.add_message(cs, ns, json.dumps({"t": ti, "x_ref": float(x_ref[i])}).encode(), ns)
        w.add_metadata("run", {**RUN, "stop_s": repr(duration), **(run or {})})
        w.add_metadata("scenario", {"text": scenario_text})
        w.add_metadata("parameters", PARAMETERS if parameters is None else parameters)
        w.add_metadata("end", {"status": "ok"})
        w.finish()
    # expected distance at the doctored sample: y above the lagged reference window
    window = (t >= T_BAD - 1.0 - 1e-12) & (t <= T_BAD + 1e-12)
    return float(x_t[k] - x_ref[window].max())


@pytest.fixture
def doctored(tmp_path):
    req = tmp_path / "doctored.yaml"
    req.write_text(REQ, encoding="utf-8")
    log = tmp_path / "run.mcap"
    dist = write_log(log, REQ)
    return req, log, dist


def test_doctored_log_fails_at_the_known_time(doctored, tmp_path, capsys):
    req, log, dist = doctored
    out = tmp_path / "report"
    rc = main([str(req), "--log", str(log), "--out", str(out)])
    stdout = capsys.readouterr().out
    assert rc == 1
    assert "6.123" in stdout
    res = json.loads((out / "results.json").read_text())
    track = next(r for r in res["requirements"] if r["id"] == "track")
    assert not track["passed"]
    assert track["worst_time"] == pytest.approx(T_BAD, abs=1e-9)
    assert track["unit"] == "cm"
    assert track["margin"] == pytest.approx((0.1 - dist) * 100, abs=1e-9)
    others = [r for r in res["requirements"] if r["id"] != "track"]
    assert all(r["passed"] for r in others)
    tilt = next(r for r in others if r["id"] == "tilt")
    assert tilt["margin"] == pytest.approx(20 - math.degrees(0.05), abs=1e-6)

    xml = JUnitXml.fromfile(str(out / "junit.xml"))
    cases = {c.name: c for suite in xml for c in suite}
    assert set(cases) == {"track", "upright", "tilt"}
    failure = cases["track"].result[0]
    assert "6.1230 s" in failure.message and "cm" in failure.message
    assert cases["upright"].is_passed and cases["tilt"].is_passed

    md = (out / "report.md").read_text()
    html = (out / "index.html").read_text()
    assert "6.123 s" in md and "6.123" in html
    assert "data:image/png;base64," in html
    # self-contained: no external scripts, styles or images
    assert "<script" not in html and "<link" not in html and 'src="http' not in html
    assert res["log_sha256"] in html


def test_clean_log_passes(tmp_path):
    req = tmp_path / "doctored.yaml"
    req.write_text(REQ, encoding="utf-8")
    log = tmp_path / "run.mcap"
    write_log(log, REQ, spike=0.0)
    assert main([str(req), "--log", str(log), "--out", str(tmp_path / "r")]) == 0
    res = json.loads((tmp_path / "r" / "results.json").read_text())
    # y is r delayed by 0.4 s < lag, so it is matched everywhere except at the start, where
    # no reference before t = 0 exists: d(0) = |y(0) - r(0)| = 0.5 sin(2 pi 0.4 / 15) m
    track = res["requirements"][0]
    assert track["margin"] == pytest.approx(10.0 - 50.0 * math.sin(2 * math.pi * 0.4 / 15),
                                            abs=1e-9)
    assert track["worst_time"] == 0.0


def test_log_of_another_scenario_is_reported(tmp_path, capsys):
    req = tmp_path / "doctored.yaml"
    req.write_text(REQ, encoding="utf-8")
    log = tmp_path / "run.mcap"
    write_log(log, REQ.replace("amplitude: 0.5 m", "amplitude: 0.4 m").replace(
        "duration: 10 s", "duration: 12 s"), spike=0.0)
    rc = main([str(req), "--log", str(log), "--out", str(tmp_path / "r")])
    out = capsys.readouterr().out
    assert rc == 1
    assert "duration" in out and "setpoint" in out
    xml = JUnitXml.fromfile(str(tmp_path / "r" / "junit.xml"))
    cases = {c.name: c for suite in xml for c in suite}
    assert not cases["log matches scenario"].is_passed


def test_unknown_signal_in_the_log_is_input_error(tmp_path, capsys):
    req = tmp_path / "doctored.yaml"
    req.write_text(REQ.replace("signal: plant.theta", "signal: plant.thetaa"), encoding="utf-8")
    log = tmp_path / "run.mcap"
    write_log(log, REQ, spike=0.0)
    assert main([str(req), "--log", str(log)]) == 2
    err = capsys.readouterr().err
    assert "did you mean 'plant.theta'" in err and f"{req}:" in err


def test_run_settings_that_differ_from_the_scenario_text_are_reported(tmp_path, capsys):
    # 'verify simulate --step 2ms --scheme jacobi' runs the same scenario text differently
    req = tmp_path / "doctored.yaml"
    req.write_text(REQ, encoding="utf-8")
    log = tmp_path / "run.mcap"
    write_log(log, REQ, spike=0.0, run={"step_s": "0.002", "scheme": "jacobi"})
    rc = main([str(req), "--log", str(log), "--out", str(tmp_path / "r")])
    out = capsys.readouterr().out
    assert rc == 1
    assert "run step: log 0.002 (as run), file 0.001" in out
    assert "run scheme: log 'jacobi' (as run), file 'gauss-seidel'" in out


def test_parameter_values_the_run_set_are_checked(tmp_path):
    req = tmp_path / "doctored.yaml"
    req.write_text(REQ, encoding="utf-8")
    log = tmp_path / "run.mcap"
    # the run was made with 'verify simulate --set plant.b_w=0.02 N*m*s/rad'
    write_log(log, REQ, spike=0.0, parameters={**PARAMETERS, "plant.b_w": "0.02"})
    assert main([str(req), "--log", str(log), "--out", str(tmp_path / "r")]) == 1
    res = json.loads((tmp_path / "r" / "results.json").read_text())
    # Table I: b_w = 0.01 N m s/rad
    assert res["metadata_issues"] == ["parameter plant.b_w: log 0.02, file 0.01 (default)"]
