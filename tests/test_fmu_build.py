"""The FMU build: validity (fmpy), spec/header/XML agreement, reproducibility, errors, CLI."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmpy.validation import validate_fmu
from test_fmu_support import built_fmus

from verifier.fmubuild import build_fmus, fmu_files, model_spec
from verifier.fmubuild.builder import FMUS_DIR, MODELS
from verifier.fmubuild.compiler import find_compiler
from verifier.cli import main
from verifier.design import design_controller
from verifier.errors import ToolError
from verifier.vehicle import load_vehicle

NAMES = ["Plant", "Sensors", "Controller", "Scenario", "PlantHiFi"]


@pytest.fixture(scope="module")
def fmus():
    return built_fmus()[0]


def _xml(path):
    with zipfile.ZipFile(path) as zf:
        return ET.fromstring(zf.read("modelDescription.xml"))


def _variables(root):
    return [sv for sv in root.find("ModelVariables")]


@pytest.mark.parametrize("name", NAMES)
def test_fmpy_validation_finds_no_problem(fmus, name):
    assert validate_fmu(str(fmus[name])) == []


@pytest.mark.parametrize("name", NAMES)
def test_archive_layout(fmus, name):
    with zipfile.ZipFile(fmus[name]) as zf:
        names = zf.namelist()
    assert "modelDescription.xml" in names
    assert f"binaries/linux64/{name}.so" in names
    for src in ("fmu_glue.c", "fmu_glue.h", "model.c", "model_variables.h",
                "fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"):
        assert f"sources/{src}" in names
    root = _xml(fmus[name])
    listed = [f.get("name") for f in root.find("CoSimulation").find("SourceFiles")]
    assert sorted(listed) == ["fmu_glue.c", "model.c"]


@pytest.mark.parametrize("name", NAMES)
def test_header_value_references_match_model_description(fmus, name):
    with zipfile.ZipFile(fmus[name]) as zf:
        header = zf.read("sources/model_variables.h").decode()
    from_header = {m[0]: int(m[1]) for m in re.findall(r"#define VR_(\w+) (\d+)", header)}
    from_xml = {sv.get("name"): int(sv.get("valueReference")) for sv in _variables(_xml(fmus[name]))}
    assert from_header == from_xml
    guid = _xml(fmus[name]).get("guid")
    assert f'#define MODEL_GUID "{guid}"' in header


@pytest.mark.parametrize("name", NAMES)
def test_every_real_has_a_defined_unit_and_every_unknown_explicit_dependencies(fmus, name):
    root = _xml(fmus[name])
    defined = {u.get("name") for u in root.find("UnitDefinitions")}
    for sv in _variables(root):
        real = sv.find("Real")
        if real is not None:
            assert real.get("unit") in defined, sv.get("name")
    for unknown in root.find("ModelStructure").iter("Unknown"):
        assert unknown.get("dependencies") is not None


def _structure(root, section):
    variables = _variables(root)
    out = {}
    for unknown in root.find("ModelStructure").find(section):
        name = variables[int(unknown.get("index")) - 1].get("name")
        deps = unknown.get("dependencies").split()
        out[name] = [variables[int(i) - 1] for i in deps]
    return out


@pytest.mark.parametrize("name", NAMES)
def test_no_output_depends_directly_on_an_input(fmus, name):
    """Sampled/integrated outputs: no direct feedthrough, so masters see no algebraic loop."""
    for out, deps in _structure(_xml(fmus[name]), "Outputs").items():
        assert all(d.get("causality") != "input" for d in deps), out


def test_sampled_outputs_depend_on_their_inputs_during_initialization(fmus):
    init = _structure(_xml(fmus["Sensors"]), "InitialUnknowns")
    assert {d.get("name") for d in init["encoder_counts"]} >= {"motor_angle", "motor_speed"}
    assert "imu_omega" in {d.get("name") for d in init["gyro_raw"]}
    assert "encoder_counts" in {d.get("name") for d in
                                _structure(_xml(fmus["Controller"]), "InitialUnknowns")["torque_cmd"]}


def test_plant_declares_its_states(fmus):
    root = _xml(fmus["Plant"])
    variables = _variables(root)
    states = []
    for unknown in root.find("ModelStructure").find("Derivatives"):
        der = variables[int(unknown.get("index")) - 1]
        states.append(variables[int(der.find("Real").get("derivative")) - 1].get("name"))
    assert states == ["x_t", "theta", "x_t_dot", "theta_dot", "T_m"]
    # the modulator derivative is where the torque command enters
    der = _structure(root, "Derivatives")
    assert "torque_cmd" in {d.get("name") for d in der["der_T_m"]}


def test_units_carry_si_base_exponents(fmus):
    units = {u.get("name"): u.find("BaseUnit") for u in _xml(fmus["Plant"]).find("UnitDefinitions")}
    assert units["N.m"].attrib == {"kg": "1", "m": "2", "s": "-2"}
    assert float(units["rpm"].get("factor")) == pytest.approx(2 * np.pi / 60)
    assert units["rad/s"].attrib == {"s": "-1", "rad": "1"}


def test_controller_start_values_come_from_the_design(fmus):
    d = design_controller(load_vehicle())
    start = {sv.get("name"): float(sv[0].get("start")) for sv in _variables(_xml(fmus["Controller"]))
             if sv.get("causality") == "parameter" and sv[0].tag == "Real"}
    assert start["period"] == d.period
    np.testing.assert_array_equal([start[f"K_{j + 1}"] for j in range(4)], d.K)
    np.testing.assert_array_equal([[start[f"M_{i + 1}_{j + 1}"] for j in range(3)] for i in range(4)], d.M)
    np.testing.assert_array_equal([[start[f"Ad_{i + 1}_{j + 1}"] for j in range(4)] for i in range(4)], d.Ad)
    np.testing.assert_array_equal([start[f"Bd_{i + 1}"] for i in range(4)], d.Bd)
    np.testing.assert_array_equal([[start[f"C_{i + 1}_{j + 1}"] for j in range(4)] for i in range(3)], d.C)


def test_plant_start_values_come_from_the_vehicle(fmus):
    v = load_vehicle()
    start = {sv.get("name"): sv[0].get("start") for sv in _variables(_xml(fmus["Plant"]))}
    assert float(start["m_b"]) == v.m_b
    assert float(start["torque_max"]) == v.torque_max
    assert float(start["tau_m"]) == v.tau_m
    assert start["ground_contact"] == "true"


def test_rebuild_is_byte_identical(fmus, tmp_path):
    again = build_fmus(out_dir=tmp_path, models=["Scenario", "Plant"])
    for name, path in again.items():
        assert path.read_bytes() == fmus[name].read_bytes(), name


def test_guid_follows_the_spec():
    v = load_vehicle()
    g1, _ = fmu_files(model_spec("Plant", v), MODELS["Plant"].source_dir)
    g2, _ = fmu_files(model_spec("Plant", v), MODELS["Plant"].source_dir)
    g3, _ = fmu_files(model_spec("Plant", v.with_values(m_b=0.6)), MODELS["Plant"].source_dir)
    assert g1 == g2 != g3


def test_missing_compiler_is_a_clear_tool_error(monkeypatch):
    monkeypatch.setenv("CC", "no-such-compiler-xyz")
    with pytest.raises(ToolError, match="CC"):
        find_compiler()
    monkeypatch.delenv("CC")
    monkeypatch.setenv("PATH", "")
    monkeypatch.setattr("importlib.util.find_spec", lambda name: None)
    with pytest.raises(ToolError, match="no C compiler"):
        find_compiler()


def test_cli_builds_and_reports_bad_input(tmp_path, capsys):
    assert main(["build", "--out", str(tmp_path), "--only", "Scenario"]) == 0
    assert (tmp_path / "Scenario.fmu").is_file()
    assert "Scenario" in capsys.readouterr().out
    assert main(["build", "--vehicle", str(tmp_path / "missing.yaml")]) == 2
    assert main(["build", "--period", "-1 ms", "--only", "Controller",
                 "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err.count("\n") == 2


def test_shipped_sources_rebuild_the_shipped_binary(fmus, tmp_path):
    """sources/ is self-contained: compiling it alone gives the binary in the FMU, bit for bit."""
    from verifier.fmubuild.compiler import compile_shared_library

    with zipfile.ZipFile(fmus["Plant"]) as zf:
        shipped = zf.read("binaries/linux64/Plant.so")
        src = tmp_path / "sources"
        src.mkdir()
        for name in zf.namelist():
            if name.startswith("sources/"):
                (src / name.split("/", 1)[1]).write_bytes(zf.read(name))
    library, diagnostics = compile_shared_library(src, ["fmu_glue.c", "model.c"], "Plant.so")
    assert diagnostics == ""
    assert library.read_bytes() == shipped
