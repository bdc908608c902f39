"""The status enums against the FMI 2.0 header, and the one unit conversion against
conversions worked out by hand (SI definitions of rpm, degree, Celsius)."""

import math
import re
from pathlib import Path

import fmpy
import numpy as np
import pint
import pytest

from verifier.master.status import FmiStatus, RunStatus
from verifier.units import base_unit_dimensions, convert, fmi_unit_to_pint


def test_fmi_status_matches_the_fmi2_header():
    header = Path(fmpy.__file__).parent / "c-code" / "fmi2FunctionTypes.h"
    block = re.search(r"typedef enum \{([^}]*)\}\s*fmi2Status;", header.read_text()).group(1)
    names = [n.strip() for n in block.split(",") if n.strip()]
    assert [s.fmi_name for s in FmiStatus] == names          # same names, same order from 0
    assert [int(s) for s in FmiStatus] == list(range(len(names)))


def test_run_status_text_and_clean_ends():
    assert RunStatus("completed") is RunStatus.COMPLETED
    assert f"{RunStatus.FALLEN}" == "fallen" and RunStatus.ERROR == "error"
    assert {s.value for s in RunStatus if s.clean} == {"ok", "completed", "fallen", "stopped",
                                                       "terminated"}
    assert {s.value for s in RunStatus if s.tool_failure} == {"error", "fatal"}
    assert FmiStatus.DISCARD.run_status is RunStatus.DISCARD
    assert FmiStatus.FATAL.run_status is RunStatus.FATAL


@pytest.mark.parametrize("value, src, dst, expected", [
    (60.0, "rpm", "rad/s", 2 * math.pi),                 # one turn per second
    (180.0, "deg", "rad", math.pi),
    (25.0, "degC", "K", 298.15),
    (1.5, "N.m", "N*m", 1.5),
    (2.0, "m/s2", "cm/s^2", 200.0),
    (3.0, "kg.m2", "g*cm^2", 3.0e7),
    (50.0, "%", "", 0.5),
    (0.25, "1", "%", 25.0),
])
def test_convert_by_hand(value, src, dst, expected):
    assert convert(value, src, dst) == pytest.approx(expected, rel=1e-12)


def test_convert_arrays_and_refuses_other_dimensions():
    out = convert(np.array([0.0, 30.0, 60.0]), "rpm", "rad/s")
    np.testing.assert_allclose(out, [0.0, math.pi, 2 * math.pi], rtol=1e-12)
    with pytest.raises(pint.DimensionalityError):
        convert(1.0, "m", "s")


def test_fmi_unit_names_and_base_units():
    assert fmi_unit_to_pint("m/s2") == "m/s^2"
    assert fmi_unit_to_pint("N.m.s/rad") == "N*m*s/rad"
    assert fmi_unit_to_pint("1") == "" and fmi_unit_to_pint(None) == ""
    # N.m = kg m^2 s^-2 (FMI BaseUnit order kg, m, s, A, K, mol, cd)
    assert base_unit_dimensions((1, 2, -2, 0, 0, 0, 0)) == {"[mass]": 1, "[length]": 2,
                                                            "[time]": -2}
    assert base_unit_dimensions((0,) * 7) == {}
    # V = kg m^2 s^-3 A^-1
    assert base_unit_dimensions((1, 2, -3, -1, 0, 0, 0)) == {
        "[mass]": 1, "[length]": 2, "[time]": -3, "[current]": -1}
