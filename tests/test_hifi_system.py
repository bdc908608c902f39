"""``system: hifi`` (the closed loop on PlantHiFi) and ``verify FILE... --design DESIGN.yaml``."""

from __future__ import annotations

import json

import pytest

from verifier.cli import main
from verifier.design import DesignInputs
from verifier.design.designfile import load_design_file
from verifier.design.inputs import design_inputs_from_mapping
from verifier.errors import InputError
from verifier.requirements.loader import load_requirement_file
from verifier.requirements.signals import default_catalog

REQ = """id: {id}
title: short tilt recovery
source: test
{extra}
scenario:
  duration: 1 s
  seed: 1
  initial_state: {{x_t: 0 m, theta: 5 deg, x_t_dot: 0 m/s, theta_dot: 0 deg/s}}
requirements:
  - id: tilt
    text: The tilt stays within 10 deg.
    source: test
    always: {{signal: plant.theta, abs: true, below: 10 deg}}
"""
DESIGN = """id: gentle
design:
  x_max: [5 cm, 20 deg, 5 cm/s, 2 rpm]
"""


def _margin(out_dir):
    res = json.loads((out_dir / "results.json").read_text())
    return res["requirements"][0]["margin"]


def test_design_file_replaces_the_files_design(tmp_path):
    inline = tmp_path / "inline.yaml"
    inline.write_text(REQ.format(id="inline", extra="design: {x_max: [5 cm, 20 deg, 5 cm/s, "
                                                     "2 rpm]}"))
    plain = tmp_path / "plain.yaml"
    plain.write_text(REQ.format(id="plain", extra=""))
    design = tmp_path / "gentle.yaml"
    design.write_text(DESIGN)
    assert main([str(inline), "--out", str(tmp_path / "a")]) == 0
    assert main([str(plain), "--out", str(tmp_path / "b"), "--design", str(design)]) == 0
    assert main([str(plain), "--out", str(tmp_path / "c")]) == 0
    assert _margin(tmp_path / "a") == _margin(tmp_path / "b") != _margin(tmp_path / "c")


def test_shipped_paper_design_is_the_default():
    assert design_inputs_from_mapping(load_design_file("requirements/designs/paper.yaml")) \
        == DesignInputs()


@pytest.mark.parametrize("text, where", [
    ("id: x\ndesign:\n  x_maxx: [1 cm, 2 deg, 1 cm/s, 1 rpm]\n", ":3: design.x_maxx"),
    ("id: x\ndesgin: {}\n", ":2: desgin"),
    ("id: x\ndesign:\n  u_max: 3 m\n", ":3: design.u_max"),
])
def test_bad_design_file_is_one_line_with_file_and_line(tmp_path, capsys, text, where):
    design = tmp_path / "bad.yaml"
    design.write_text(text)
    plain = tmp_path / "plain.yaml"
    plain.write_text(REQ.format(id="plain", extra=""))
    assert main([str(plain), "--design", str(design), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"bad.yaml{where}" in err[0], err


def test_hifi_system_has_the_hifi_signals(tmp_path):
    path = tmp_path / "hifi.yaml"
    path.write_text(REQ.format(id="hifi", extra="system: hifi").replace(
        "plant.theta, abs", "plant.slip_velocity_1, abs").replace("below: 10 deg",
                                                                   "below: 5 cm/s"))
    rf = load_requirement_file(path)
    assert rf.system == "hifi"
    rf.bind(default_catalog(rf.system))
    plain = tmp_path / "plain.yaml"
    plain.write_text(path.read_text().replace("system: hifi", ""))
    other = load_requirement_file(plain)
    with pytest.raises(InputError, match="slip_velocity_1"):
        other.bind(default_catalog(other.system))
    # it runs on PlantHiFi: the wheels creep by less than 5 cm/s while it recovers 5 deg
    assert main([str(path), "--out", str(tmp_path / "o")]) == 0


def test_unknown_system_name_is_a_missing_file(tmp_path, capsys):
    path = tmp_path / "x.yaml"
    path.write_text(REQ.format(id="x", extra="system: hifii"))
    assert main([str(path), "--out", str(tmp_path / "o")]) == 2
    assert "system file not found" in capsys.readouterr().err


# -- vehicle overrides and campaign samples reach PlantHiFi --------------------------------

HIFI_REQ = REQ.format(id="hifi_vehicle", extra="system: hifi\n{vehicle}").replace(
    "  seed: 1\n", "  seed: 1\n{parameters}")


def _hifi_run(tmp_path, name, vehicle="", parameters="", varied=None):
    from verifier.requirements.runs import simulate_scenario
    path = tmp_path / f"{name}.yaml"
    path.write_text(HIFI_REQ.replace("{vehicle}", vehicle).replace("{parameters}", parameters))
    rf = load_requirement_file(path)
    return simulate_scenario(rf, rf.scenario, None, varied=varied)


def test_hifi_section_of_a_vehicle_override_reaches_planthifi(tmp_path):
    """A ``hifi:`` value of a file's ``vehicle:`` block and of a campaign sample gives the
    run that setting the PlantHiFi parameter itself gives (scenario.parameters, a path that
    bypasses the vehicle), and differs from the nominal run."""
    via_vehicle = _hifi_run(tmp_path, "vehicle", vehicle="vehicle: {hifi: {winding_resistance: 10 ohm}}")
    via_sample = _hifi_run(tmp_path, "sample", varied={"vehicle.hifi.winding_resistance": "10 ohm"})
    direct = _hifi_run(tmp_path, "direct",
                       parameters="  parameters: {plant.resistance: 10 ohm}\n")
    nominal = _hifi_run(tmp_path, "nominal")
    assert via_vehicle.parameters["plant.resistance"] == 10.0
    assert via_sample.parameters["plant.resistance"] == 10.0
    theta = {k: r["plant.theta"].values for k, r in
             (("vehicle", via_vehicle), ("sample", via_sample), ("direct", direct),
              ("nominal", nominal))}
    assert (theta["vehicle"] == theta["direct"]).all()
    assert (theta["sample"] == theta["direct"]).all()
    assert abs(theta["nominal"] - theta["direct"]).max() > 1e-3   # the stronger back-EMF damping shows


def test_hifi_system_is_re_exported_with_a_scenario_and_baked(tmp_path):
    """export_scenario_ssp on BalancingRobotHiFi.ssp keeps PlantHiFi as the plant and bakes
    the scenario and a PlantHiFi parameter into its start values: fmpy's SSP simulator,
    which reads no SSV parameter binding, reproduces our run of the original package (its
    row k is our step k + 1 under Jacobi; it starts from rest, as fmpy does not resolve the
    outputs at t0 for the controller's first sample, tests/test_ssp_engines.py)."""
    import numpy as np
    from fmpy import read_model_description
    from fmpy.ssp.simulation import simulate_ssp

    from verifier.master import export_scenario_ssp, simulate
    from verifier.requirements.runs import system_ssp
    from verifier.scenario import scenario_from_text
    from verifier.system.ssp_read import read_ssp

    scenario = scenario_from_text("""
scenario:
  duration: 1.5 s
  setpoint: {kind: step, time: 0.2 s, final: 0.1 m}
  push: {time: 1 s, force: 1 N, duration: 0.1 s}
  parameters:
    controller.full_state: true
    sensors.noise: false
""")
    hifi = system_ssp("hifi")
    out = export_scenario_ssp(scenario, tmp_path / "HiFi.ssp", ssp=hifi,
                              parameters={"plant.backlash": "3 deg"})
    system = read_ssp(out, tmp_path / "x")
    assert system.name == "BalancingRobotHiFi"
    plant = read_model_description(str(system.components["plant"].fmu_path))
    assert plant.modelName == "PlantHiFi"
    start = {v.name: v.start for v in plant.modelVariables}
    assert float(start["backlash"]) == pytest.approx(np.radians(3.0), rel=1e-12)
    fm = simulate_ssp(str(out), stop_time=1.5, step_size=1e-3)
    ours = simulate(scenario, ssp=hifi, scheme="jacobi", parameters={"plant.backlash": "3 deg"})
    nominal = simulate(scenario, ssp=hifi, scheme="jacobi")
    n = 990   # before the push edge at 1 s (fmpy's accumulated time may move it a step)
    for name in ("plant.x_t", "plant.theta", "plant.wheel_angle_1", "controller.torque_cmd"):
        np.testing.assert_array_equal(fm[name][:n].astype(float),
                                      ours[name].values[1:n + 1].astype(float), err_msg=name)
    assert np.abs(ours["plant.theta"].values - nominal["plant.theta"].values).max() > 1e-5


def _without_place(obj):
    """A dataclass without where it was read from (file, text, line)."""
    from dataclasses import fields, is_dataclass, replace
    if not is_dataclass(obj):
        return obj
    return replace(obj, **{f.name: None for f in fields(obj) if f.name in ("file", "text", "line")})


def test_validated_files_run_the_validated_design_on_both_plants():
    """requirements/validated/ holds the paper's three files on each plant with the shipped
    validated design as their design: block (kept equal to the design file here)."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    design = load_design_file(root / "requirements/designs/validated.yaml")
    assert design_inputs_from_mapping(design) != DesignInputs()
    files = sorted((root / "requirements/validated").glob("*.yaml"))
    names = {f.name for f in files}
    stems = ("sine_tracking", "initial_angle", "push_recovery")
    assert names == {f"{p}{s}.yaml" for p in ("", "hifi_") for s in stems}
    for f in files:
        rf = load_requirement_file(f)
        assert rf.design == design, f.name
        assert rf.system == ("hifi" if f.name.startswith("hifi_") else None), f.name
        original = load_requirement_file(
            root / "requirements" / ("hifi/" if rf.system else "") / f.name.replace("hifi_", ""))
        for part in ("scenario", "search", "sweep"):
            assert _without_place(getattr(rf, part)) == \
                _without_place(getattr(original, part)), (f.name, part)
        assert [r.id for r in rf.requirements] == [r.id for r in original.requirements]
