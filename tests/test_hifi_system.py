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
