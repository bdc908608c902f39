"""Integer parameters are checked against the FMI 2.0 Integer type (32 bits) and the
variable's declared min/max before any FMU call: a value that would wrap (2^32 + 1 runs
the noise of seed 1) or that the model description excludes is refused with the field or
file:line that set it, exit 2, and no log is written."""

from __future__ import annotations

import subprocess
import sys

import pytest

from test_master_toyfmu import project_ssp
from verifier.errors import InputError
from verifier.master import simulate
from verifier.master.limits import FMI2_INTEGER_MAX, FMI2_INTEGER_MIN
from verifier.scenario import Scenario, scenario_from_text


def test_fmi2_integer_is_c_int32():
    import ctypes

    from fmpy.fmi2 import fmi2Integer

    bits = 8 * ctypes.sizeof(fmi2Integer)
    assert (FMI2_INTEGER_MIN, FMI2_INTEGER_MAX) == (-2 ** (bits - 1), 2 ** (bits - 1) - 1)


@pytest.mark.parametrize("key, value, fragment", [
    ("sensors.seed", 2**32 + 1, "sensors.seed = 4294967297 is outside the FMI 2.0 Integer range"),
    ("sensors.seed", 2**70, "is outside the FMI 2.0 Integer range"),
    ("sensors.seed", 10**20, "is outside the FMI 2.0 Integer range"),
    ("sensors.seed", -5, "sensors.seed = -5 is below its declared minimum 0"),
    ("scenario.table_n", 99, "scenario.table_n = 99 is above its declared maximum 64"),
    ("scenario.setpoint_kind", -1, "below its declared minimum 0"),
])
def test_override_out_of_range_is_refused_before_the_run(tmp_path, key, value, fragment):
    log = tmp_path / "never.mcap"
    with pytest.raises(InputError) as info:
        simulate(Scenario(duration=0.01), ssp=project_ssp(), log=log,
                 parameters={key: value})
    assert fragment in info.value.message and info.value.field == key
    assert not log.exists() and not (tmp_path / "never.mcap.partial").exists()


def test_limits_are_inclusive():
    simulate(Scenario(duration=0.002), ssp=project_ssp(), record=False,
             parameters={"sensors.seed": FMI2_INTEGER_MAX, "scenario.table_n": 0})


def test_scenario_parameter_names_its_line():
    text = "scenario:\n  duration: 0.01 s\n  parameters:\n    scenario.table_n: 65\n"
    with pytest.raises(InputError) as info:
        simulate(scenario_from_text(text, "s.yaml"), ssp=project_ssp())
    assert info.value.file == "s.yaml" and info.value.line == 4
    assert "above its declared maximum 64" in info.value.message


def test_cli_set_is_one_line_exit_2(tmp_path):
    scen = tmp_path / "s.yaml"
    scen.write_text("scenario:\n  duration: 0.01 s\n")
    cp = subprocess.run([sys.executable, "-m", "verifier.cli", "simulate", str(scen), "--ssp",
                         str(project_ssp()), "--log", "x.mcap", "--set",
                         "sensors.seed=4294967297"], cwd=tmp_path, capture_output=True,
                        text=True)
    assert cp.returncode == 2, cp.stderr
    assert cp.stderr.count("\n") == 1 and "Traceback" not in cp.stderr
    assert "sensors.seed: sensors.seed = 4294967297 is outside" in cp.stderr
    assert not (tmp_path / "x.mcap").exists()
