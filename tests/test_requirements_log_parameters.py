"""A recorded MCAP log is checked against the requirement file's parameter values.

Real runs on the FMU closed loop (1 s each): the file's ``scenario.parameters`` are looked up
in the parameters the log records (not among its signals), and every parameter value the
file implies (vehicle and design overrides, scenario parameters, seed, step, scheme) is
compared with the value the run used. The expected numbers come from the paper's nominal
vehicle (Table I: m_b = 0.5 kg) and the controller period (1 ms, §V-C).
"""

import json

import pytest

from verifier.cli import main

BASE = """id: logged
title: Short run for log checks
source: paper §IV-B
scenario:
  duration: 1 s
  step: 1 ms
  seed: 1
  setpoint: {kind: constant, value: 0 m}
  push: {time: 0.2 s, force: 1 N, duration: 0.1 s}
  parameters:
    controller.full_state: true
    plant.push_model: 1
    plant.tau_m: 0 s
requirements:
  - id: upright
    text: does not fall
    source: paper §IV-B
    no_event: {signal: plant.fallen}
  - id: tilt
    text: tilt below 20 deg
    source: paper §V-B
    always: {signal: plant.theta, abs: true, below: 20 deg}
"""

HEAVY = "vehicle:\n  chassis: {mass: 0.9 kg}\n"


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    """Logs of the nominal file and of the file with a 0.9 kg chassis, from real runs."""
    d = tmp_path_factory.mktemp("logs")
    out = {}
    for name, extra in (("nominal", ""), ("heavy", HEAVY)):
        f = d / f"{name}.yaml"
        f.write_text(BASE + extra, encoding="utf-8")
        assert main([str(f), "--out", str(d / name), "--jobs", "1"]) == 0
        out[name] = d / name / "runs" / "nominal.mcap"
        assert out[name].is_file()
    return out


def _verify(tmp_path, text, log, capsys):
    f = tmp_path / "file.yaml"
    f.write_text(text, encoding="utf-8")
    rc = main([str(f), "--log", str(log), "--out", str(tmp_path / "r")])
    cap = capsys.readouterr()
    issues = []
    if (tmp_path / "r" / "results.json").is_file():
        issues = json.loads((tmp_path / "r" / "results.json").read_text())["metadata_issues"]
    return rc, cap, issues, f


def test_own_log_with_scenario_parameters_passes(tmp_path, logs, capsys):
    # controller.full_state is a parameter, not a logged signal: looked up in the
    # log's parameters record (it used to fail with "unknown parameter ... in the log")
    rc, cap, issues, _ = _verify(tmp_path, BASE, logs["nominal"], capsys)
    assert rc == 0, cap.out + cap.err
    assert issues == []


def test_own_log_with_vehicle_override_passes(tmp_path, logs, capsys):
    rc, cap, issues, _ = _verify(tmp_path, BASE + HEAVY, logs["heavy"], capsys)
    assert rc == 0, cap.out + cap.err
    assert issues == []


def test_misspelt_parameter_is_input_error(tmp_path, logs, capsys):
    rc, cap, _, f = _verify(tmp_path, BASE.replace("controller.full_state",
                                                   "controller.full_stat"),
                            logs["nominal"], capsys)
    assert rc == 2
    assert f"{f}:" in cap.err and "did you mean 'controller.full_state'" in cap.err


def _issue(issues, name):
    hits = [i for i in issues if i.startswith(f"parameter {name}:")]
    assert len(hits) == 1, issues
    return hits[0]


def test_vehicle_override_against_nominal_log(tmp_path, logs, capsys):
    rc, cap, issues, _ = _verify(tmp_path, BASE + HEAVY, logs["nominal"], capsys)
    assert rc == 1
    m_b = _issue(issues, "plant.m_b")
    assert "log 0.5" in m_b and "file 0.9" in m_b and "vehicle" in m_b
    # the gains are designed for the heavier chassis too: reported, not hidden
    assert any(i.startswith("parameter controller.K_1:") for i in issues)
    # the console shows the first ones and a count, the reports every one
    assert "log mismatch: parameter controller.Ad_1_2" in cap.out
    assert f"and {len(issues) - 12} more" in cap.out
    md = (tmp_path / "r" / "report.md").read_text()
    assert all(i in md for i in issues)


def test_nominal_file_against_vehicle_override_log(tmp_path, logs, capsys):
    rc, _, issues, _ = _verify(tmp_path, BASE, logs["heavy"], capsys)
    assert rc == 1
    m_b = _issue(issues, "plant.m_b")
    assert "log 0.9" in m_b and "file 0.5" in m_b


def test_design_period_against_nominal_log(tmp_path, logs, capsys):
    rc, _, issues, _ = _verify(tmp_path, BASE + "design:\n  period: 2 ms\n",
                               logs["nominal"], capsys)
    assert rc == 1
    period = _issue(issues, "controller.period")
    assert "log 0.001" in period and "file 0.002" in period and "design" in period
    # the vehicle did not change
    assert not any(i.startswith("parameter plant.") for i in issues)


def test_every_mismatch_is_reported(tmp_path, logs, capsys):
    text = (BASE.replace("plant.tau_m: 0 s", "plant.tau_m: 5 ms")
            .replace("seed: 1", "seed: 7").replace("step: 1 ms", "step: 2 ms")
            + "  - id: x\n    text: x\n    source: x\n"
              "    always: {signal: plant.x_t, abs: true, below: 1 m}\n")
    text = text.replace("setpoint:", "scheme: jacobi\n  setpoint:")
    rc, _, issues, _ = _verify(tmp_path, text, logs["nominal"], capsys)
    assert rc == 1
    assert "file 0.005 (scenario.parameters)" in _issue(issues, "plant.tau_m")
    assert "log 1, file 7" in _issue(issues, "sensors.seed")
    for field in ("step", "scheme", "seed"):
        assert any(i.startswith(f"scenario {field}:") for i in issues), (field, issues)
