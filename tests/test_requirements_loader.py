"""Loading requirement files: schema, units to SI, the requirement's own unit, sweeps."""

import math
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from verifier.errors import InputError
from verifier.requirements import load_requirement_file, requirement_file_from_text
from verifier.requirements.loader import sweep_points
from verifier.requirements.schema import schema
from verifier.requirements.signals import SignalCatalog, SignalInfo, fmi_unit_to_pint

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted((ROOT / "requirements").glob("*.yaml"))

CAT = SignalCatalog({
    "plant.x_t": SignalInfo("plant.x_t", "m"), "plant.theta": SignalInfo("plant.theta", "rad"),
    "scenario.x_ref": SignalInfo("scenario.x_ref", "m"),
    "plant.gearbox_speed_rpm": SignalInfo("plant.gearbox_speed_rpm", "rpm"),
    "plant.imu_omega": SignalInfo("plant.imu_omega", "rad/s"),
    "plant.fallen": SignalInfo("plant.fallen", "", "Boolean")})

TEXT = """id: t
title: t
scenario: {duration: 20 s, push: {time: 1 s, force: 2 N, duration: 0.5 s}}
sweep:
  push.force: [1 N, 2000 mN]
  initial_state.theta: {from: 0 deg, to: 10 deg, step: 5 deg}
requirements:
  - id: a
    text: a
    tracks: {signal: plant.x_t, reference: scenario.x_ref, tolerance: 10 cm, lag: 1000 ms}
  - id: b
    text: b
    always: {signal: plant.imu_omega, abs: true, below: 250 deg/s, from: 2 s}
  - id: c
    text: c
    settles: {signal: plant.theta, target: 0 deg, band: 2 deg, within: 3 s, hold: 1 s}
"""


def test_schema_is_valid_and_accepts_the_shipped_files():
    jsonschema.Draft202012Validator.check_schema(schema())
    from verifier.yamlfile import load_yaml
    assert SHIPPED, "requirements/*.yaml"
    for path in SHIPPED:
        jsonschema.validate(load_yaml(path).value, schema())


def test_shipped_files_load():
    for path in SHIPPED:
        rf = load_requirement_file(path)
        assert rf.requirements and rf.source.startswith("paper")


def test_quantities_to_signal_units_and_own_units():
    rf = requirement_file_from_text(TEXT, "t.yaml").bind(CAT)
    a, b, c = rf.requirements
    assert a.params["tolerance"] == pytest.approx(0.1) and a.params["lag"] == pytest.approx(1.0)
    assert a.unit == "cm" and a.margin_in_unit(0.0123) == pytest.approx(1.23)
    assert b.params["below"] == pytest.approx(math.radians(250)) and b.unit == "deg/s"
    assert b.params["from"] == 2.0 and b.params["abs"] is True
    assert b.margin_in_unit(math.radians(10)) == pytest.approx(10.0)
    assert c.params["band"] == pytest.approx(math.radians(2)) and c.params["hold"] == 1.0


def test_sweep_grid_and_scenario_replacement():
    rf = requirement_file_from_text(TEXT, "t.yaml")
    points = sweep_points(rf.sweep)
    assert len(points) == 2 * 3
    assert points[1] == {"push.force": "1 N", "initial_state.theta": "5 deg"}
    sc = rf.scenario_with(points[-1])
    assert sc.push.force == pytest.approx(2.0) and sc.push.time == 1.0
    assert sc.initial_state["theta"] == pytest.approx(math.radians(10))
    assert rf.scenario.push.force == 2.0          # the file's scenario is unchanged


def test_errors_name_line_and_field():
    bad = TEXT.replace("tolerance: 10 cm", "tolerance: 10 deg")
    rf = requirement_file_from_text(bad, "t.yaml")
    with pytest.raises(InputError) as exc:
        rf.bind(CAT)
    assert exc.value.line == 10 and exc.value.field == "requirements.0.tracks.tolerance"
    assert "wrong dimension" in str(exc.value)


@pytest.mark.parametrize("unit, pint_text", [("m/s2", "m/s^2"), ("N.m", "N*m"), ("rpm", "rpm"),
                                              ("rad/s", "rad/s"), ("1", ""), (None, "")])
def test_fmi_units(unit, pint_text):
    assert fmi_unit_to_pint(unit) == pint_text


def test_run_that_stops_early_keeps_a_measured_violation_but_no_pass_margin():
    """The robot fell at 2 s of a 20 s window: a bound already broken at 1 s is a measured
    failure with its margin; a bound that held until 2 s fails with no margin."""
    from types import SimpleNamespace

    from verifier.requirements.evaluate import evaluate_requirement

    rf = requirement_file_from_text(TEXT.replace("from: 2 s", "from: 0 s")).bind(CAT)
    req = next(r for r in rf.requirements if r.id == "b")
    t = np.arange(0, 2.0005, 1e-3)
    over = np.where(np.abs(t - 1.0) < 1e-9, math.radians(300.0), math.radians(100.0))
    signals = {"plant.imu_omega": SimpleNamespace(t=t, values=over, unit="rad/s")}
    res = evaluate_requirement(req, signals, start=0.0, stop=20.0, step=1e-3, status="fallen")
    assert not res.passed
    assert res.margin == pytest.approx(250.0 - 300.0)  # in the requirement's unit, deg/s
    assert res.worst_time == pytest.approx(1.0)
    signals["plant.imu_omega"].values = np.full(t.shape, math.radians(100.0))
    res = evaluate_requirement(req, signals, start=0.0, stop=20.0, step=1e-3, status="fallen")
    assert not res.passed and res.margin is None
    assert "ended at t = 2.0000 s" in res.message


@pytest.mark.parametrize("name, hint", [
    ("plant.thetaa", "plant.theta"),          # misspelt variable
    ("robot.gearbox_speed_rpm", "plant.gearbox_speed_rpm"),   # wrong component
    ("sensors.x_ref", "scenario.x_ref"),
    ("plant.torque_cmd", None)])              # nothing close
def test_unknown_signal_suggests_the_closest(name, hint):
    rf = requirement_file_from_text(TEXT.replace("signal: plant.imu_omega", f"signal: {name}"),
                                    "t.yaml")
    with pytest.raises(InputError) as exc:
        rf.bind(CAT)
    msg = str(exc.value)
    assert f"unknown signal '{name}'" in msg
    if hint is None:
        assert "did you mean" not in msg
    else:
        assert msg.endswith(f"(did you mean '{hint}'?)")
