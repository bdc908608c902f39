"""Bad input is an InputError naming what is wrong (CLI: one line, exit 2), never a
traceback, a silent run or a lost reason: non-finite values, a parameter value the FMU
rejects at initialization, too many table points, an absurd number of steps, an SSD
connector unit that contradicts the FMU."""

from __future__ import annotations

import math
import subprocess
import sys
import zipfile

import pytest

from test_master_toyfmu import project_ssp, toy_ssp
from verifier.errors import InputError
from verifier.master import simulate
from verifier.scenario import Scenario, scenario_from_text

LOOP = [("plant", "y", "ctrl", "u"), ("ctrl", "y", "plant", "u")]


@pytest.fixture(scope="module")
def loop_ssp(tmp_path_factory):
    return toy_ssp(tmp_path_factory.mktemp("bad"), {"plant": "integrator", "ctrl": "sampled"},
                   LOOP, parameters={"plant.x0": 1.0, "ctrl.k": -20.0})


@pytest.mark.parametrize("value", ["1e400 m", math.inf, -math.inf, math.nan, "nan m"])
def test_non_finite_overrides_are_refused(loop_ssp, tmp_path, value):
    log = tmp_path / "never.mcap"
    with pytest.raises(InputError, match="finite") as info:
        simulate(Scenario(duration=0.01), ssp=loop_ssp, parameters={"plant.x0": value},
                 log=log)
    assert "plant.x0" in str(info.value)
    assert not log.exists()


def test_non_finite_scenario_values_name_file_and_line():
    text = "scenario:\n  duration: 1 s\n  parameters:\n    plant.r_w: 1e400 m\n"
    with pytest.raises(InputError, match="finite") as info:
        scenario_from_text(text, "s.yaml")
    assert info.value.file == "s.yaml" and info.value.line == 4
    with pytest.raises(InputError, match="finite") as info:
        scenario_from_text("scenario:\n  duration: 1 s\n  push: {time: 1e999 s, force: 1 N, "
                           "duration: 1 s}\n", "s.yaml")
    assert info.value.line == 3


def test_non_finite_ssv_value_names_the_element(loop_ssp, tmp_path):
    bad = tmp_path / "inf.ssp"
    with zipfile.ZipFile(loop_ssp) as src, zipfile.ZipFile(bad, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "resources/plant.ssv":
                assert b'value="1.0"' in data
                data = data.replace(b'value="1.0"', b'value="INF"')
            dst.writestr(item, data)
    with pytest.raises(InputError, match=r"ssv:Parameter 'x0': value 'INF' is not finite") \
            as info:
        simulate(Scenario(duration=0.01), ssp=bad)
    assert info.value.file.endswith("resources/plant.ssv") and info.value.line


REJECTED = "scenario:\n  duration: 0.1 s\n  parameters:\n    plant.max_step: 0 s\n"


def test_parameter_rejected_by_the_fmu_gives_its_reason(tmp_path):
    log = tmp_path / "never.mcap"
    with pytest.raises(InputError) as info:
        simulate(scenario_from_text(REJECTED, "r.yaml"), ssp=project_ssp(), log=log)
    text = str(info.value)
    # the plant's own logger message, attributed to the plant, at the line of the value
    assert "plant rejected its parameter values at initialization" in text
    assert "'max_step' = 0 is out of range: max_step must be > 0" in text
    assert info.value.file == "r.yaml" and info.value.line == 4
    assert not log.exists()


def test_cli_rejected_parameter_is_one_line_exit_2(tmp_path):
    scen = tmp_path / "r.yaml"
    scen.write_text(REJECTED)
    cp = subprocess.run([sys.executable, "-m", "verifier.cli", "simulate", str(scen), "--ssp",
                         str(project_ssp()), "--log", "x.mcap"], cwd=tmp_path,
                        capture_output=True, text=True)
    assert cp.returncode == 2, cp.stderr
    assert cp.stderr.count("\n") == 1 and "max_step must be > 0" in cp.stderr
    assert f"{scen}:4" in cp.stderr
    assert not (tmp_path / "x.mcap").exists()


def test_table_with_too_many_points_names_the_line():
    points = ", ".join(f"[{i} s, 0 m]" for i in range(65))
    text = f"scenario:\n  duration: 1 s\n  setpoint:\n    kind: table\n    points: [{points}]\n"
    with pytest.raises(InputError, match="at most 64 points") as info:
        scenario_from_text(text, "t.yaml")
    assert info.value.file == "t.yaml" and info.value.line == 5


def test_absurd_number_of_steps(loop_ssp):
    with pytest.raises(InputError, match="more than the 1e\\+08") as info:
        scenario_from_text("scenario:\n  duration: 1e9 s\n  step: 1 ns\n", "d.yaml")
    assert info.value.line == 2
    for kwargs in ({"duration": 1e9, "step": 1e-9}, {"duration": math.inf},
                   {"step": math.nan}):
        with pytest.raises(InputError, match="more than the 1e\\+08|finite|must be positive"):
            simulate(Scenario(duration=1.0), ssp=loop_ssp, record=False, **kwargs)


def test_connector_unit_contradicting_the_fmu(tmp_path):
    from verifier.system.closed_loop import structure_from_fmus
    from verifier.system.ssp_write import write_ssp
    from test_master_toyfmu import build_toy_fmu

    fmus = {"plant": build_toy_fmu(tmp_path, "P", "integrator"),
            "ctrl": build_toy_fmu(tmp_path, "C", "sampled")}
    system = structure_from_fmus("Units", fmus, LOOP)
    system.components["plant"].connectors["y"].unit = "s"     # the FMU says m
    bad = write_ssp(system, tmp_path / "bad.ssp")
    with pytest.raises(InputError, match=r"ssd:Connector 'y' of component 'plant': unit 's' "
                       r"contradicts the FMU, whose variable is in 'm'") as info:
        simulate(Scenario(duration=0.01), ssp=bad)
    assert info.value.file.endswith("SystemStructure.ssd") and info.value.line
    # the same unit under its own name is fine
    system.components["plant"].connectors["y"].unit = "m"
    ok = write_ssp(system, tmp_path / "ok.ssp")
    assert simulate(Scenario(duration=0.01), ssp=ok).status == "completed"
