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
    # decided: an evaluated-only run stopped early once every verdict was decided
    assert {s.value for s in RunStatus if s.clean} == {"ok", "completed", "fallen", "stopped",
                                                       "terminated", "decided"}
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


def test_scheme_registry_is_the_one_list():
    """The scenario parser, the CLI choices and the requirement schema name the schemes of
    the registry, and every spelling resolves to its scheme."""
    import json

    from verifier.master.schemes import SCHEMES, scheme_named
    from verifier.scenario import SCHEMES as SCENARIO_SCHEMES

    assert SCENARIO_SCHEMES == tuple(SCHEMES)
    schema = json.loads((Path(__file__).parents[1] / "verifier/requirements/schema.json")
                        .read_text())
    assert _find_enum(schema, "scheme") == list(SCHEMES)
    for s in SCHEMES.values():
        for spelling in (s.name, s.name.upper(), *s.aliases):
            assert scheme_named(spelling) is s


def _find_enum(node, key):
    if isinstance(node, dict):
        if key in node and isinstance(node[key], dict) and "enum" in node[key]:
            return node[key]["enum"]
        for v in node.values():
            found = _find_enum(v, key)
            if found is not None:
                return found
    if isinstance(node, list):
        for v in node:
            found = _find_enum(v, key)
            if found is not None:
                return found
    return None


def test_scheme_orders_on_a_loop_with_one_stateful_component():
    """a (stateful) -> b -> c -> a: Gauss-Seidel cuts the connection into the stateful a and
    steps a, b, c; Jacobi keeps the given order and routes everything at the start."""
    from verifier.master.schemes import GAUSS_SEIDEL, JACOBI

    edges = [("a", "b"), ("b", "c"), ("c", "a")]
    order, cut = GAUSS_SEIDEL.order(["c", "b", "a"], edges, ["a"])
    assert order == ["a", "b", "c"] and cut == {("c", "a")}
    assert JACOBI.order(["c", "b", "a"], edges, ["a"]) == (["c", "b", "a"], None)
    assert JACOBI.at_start(later=False, cut_edge=False)
    assert not GAUSS_SEIDEL.at_start(later=False, cut_edge=False)
    from verifier.errors import InputError
    with pytest.raises(InputError, match="Gauss-Seidel scheme only"):
        JACOBI.order(["a", "b"], [], [], explicit="b,a")


def test_fmu_models_registry_feeds_builder_and_closed_loop():
    from verifier.fmubuild.models import FMUS_DIR, MODELS
    from verifier.system.closed_loop import COMPONENTS

    on_disk = {p.parent.name for p in FMUS_DIR.glob("*/spec.py")}
    assert {m.folder for m in MODELS.values()} == on_disk
    assert all((m.source_dir / "model.c").is_file() for m in MODELS.values())
    assert set(COMPONENTS.values()) == {m.name for m in MODELS.values() if m.replaces is None}
    assert {m.instance for m in MODELS.values()} == set(COMPONENTS)
