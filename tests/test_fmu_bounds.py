"""Validation once: every FMU refuses, at fmi2SetReal/fmi2SetInteger, a value just outside a
bound its modelDescription.xml declares and accepts the value at the bound.

The bounds are read here from the XML with the standard library's parser (not through the
generator, fmpy or the glue), so the test checks that what the model description says is
what the binary enforces - including the strict bounds (``r_w > 0``), which FMI 2.0 can
write only as the next representable value. A value at the bound must also pass
initialization, unless a check relating it to another variable refuses it: model.c must not
re-check a range more strictly than the XML. The master's
own integer limits (verifier/master/limits.py) still answer first, with their located
errors, and a Real the FMU refuses is reported with the FMU's message at the line that set it.
"""

from __future__ import annotations

import ctypes
import math
import zipfile
import xml.etree.ElementTree as ET

import pytest
from test_fmu_support import FMI2_ERROR, FMI2_OK, Instance, built_fmus

from verifier.errors import InputError

FMUS = ("Plant", "PlantHiFi", "Sensors", "Controller", "Scenario")
INT32 = (-2**31, 2**31 - 1)


def declared_bounds(fmu) -> list[tuple[str, str, str | None, str | None, str | None]]:
    """(name, type, min, max, start) of every variable with a min or max attribute."""
    with zipfile.ZipFile(fmu) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    out = []
    for sv in root.iter("ScalarVariable"):
        typ = next(iter(sv))
        lo, hi = typ.get("min"), typ.get("max")
        if lo is not None or hi is not None:
            out.append((sv.get("name"), typ.tag, lo, hi, typ.get("start")))
    return out


def _cases():
    for name in FMUS:
        fmu = built_fmus()[0][name]
        for var, typ, lo, hi, start in declared_bounds(fmu):
            for side, text in (("min", lo), ("max", hi)):
                if text is not None:
                    yield name, var, typ, side, text, start


CASES = list(_cases())


def _set(inst, var, typ, value) -> int:
    vr = (ctypes.c_uint * 1)(inst.vr(var))
    if typ == "Real":
        return inst.status_of("fmi2SetReal", vr, 1, (ctypes.c_double * 1)(value))
    return inst.status_of("fmi2SetInteger", vr, 1, (ctypes.c_int * 1)(value))


def _outside_and_at(typ, side, text):
    if typ == "Real":
        at = float(text)
        return math.nextafter(at, -math.inf if side == "min" else math.inf), at
    at = int(text)
    return (at - 1 if side == "min" else at + 1), at


def test_every_fmu_declares_bounds():
    """The test covers something: each FMU has bounded variables, the strict ones included."""
    per_fmu = {name: [c for c in CASES if c[0] == name] for name in FMUS}
    assert all(per_fmu.values()), {k: len(v) for k, v in per_fmu.items()}
    # r_w > 0 is written as the smallest positive double, not as an inclusive 0
    plant = {c[1]: c[4] for c in per_fmu["Plant"] if c[3] == "min"}
    assert float(plant["r_w"]) == 5e-324 and float(plant["I_b"]) == 0.0


@pytest.mark.parametrize("name, var, typ, side, text, start", CASES,
                         ids=[f"{c[0]}.{c[1]}.{c[3]}" for c in CASES])
def test_just_outside_is_refused_and_the_bound_accepted(name, var, typ, side, text, start):
    fmu = built_fmus()[0][name]
    outside, at = _outside_and_at(typ, side, text)
    # a bound at the end of fmi2Integer has nothing outside it: only the bound is tried
    if typ != "Integer" or INT32[0] <= outside <= INT32[1]:
        inst = Instance(fmu, "outside")
        try:
            inst.slave.setupExperiment(startTime=0.0)
            assert _set(inst, var, typ, outside) == FMI2_ERROR
            message = inst.errors()[-1]
            assert message.startswith(f"fmi2Set{typ}: '{var}' = ") and "out of range" in message
            assert f"{var} must be " in message
            # nothing was set: the error state still reads (for debugging) the start value
            assert inst.get(var) == (float(start) if typ == "Real" else int(start))
        finally:
            inst.slave.freeInstance()
    inst = Instance(fmu, "at")
    try:
        inst.slave.setupExperiment(startTime=0.0)
        assert _set(inst, var, typ, at) == FMI2_OK, inst.errors()
        inst.slave.enterInitializationMode()
        # model.c does not re-check the range more strictly than the model description; it
        # may refuse the value only through a relation to another variable ("slip needs
        # mu_static > 0", "a table setpoint (setpoint_kind 4) needs table_n >= 1")
        if inst.status_of("fmi2ExitInitializationMode") != FMI2_OK:
            assert any(var in m and " needs " in m for m in inst.errors()), inst.errors()
        assert inst.get(var) == at
    finally:
        inst.slave.freeInstance()


def test_nan_is_outside_every_bound():
    inst = Instance(built_fmus()[0]["Sensors"], "nan")
    try:
        assert _set(inst, "sample_period", "Real", math.nan) == FMI2_ERROR
        assert "'sample_period' = nan is out of range" in inst.errors()[-1]
    finally:
        inst.slave.freeInstance()


def test_a_restored_fmu_state_is_held_to_the_same_bounds():
    """A serialized state is plain bytes: one whose r_w is 0 is refused like fmi2SetReal 0."""
    from fmpy.fmi2 import fmi2FMUstate
    inst = Instance(built_fmus()[0]["Plant"], "state").init()
    try:
        state, size = fmi2FMUstate(), ctypes.c_size_t()
        assert inst.status_of("fmi2GetFMUstate", ctypes.byref(state)) == FMI2_OK
        assert inst.status_of("fmi2SerializedFMUstateSize", state, ctypes.byref(size)) == FMI2_OK
        buf = (ctypes.c_char * size.value)()
        assert inst.status_of("fmi2SerializeFMUstate", state, buf, size.value) == FMI2_OK
        r_w = ctypes.c_double(inst.get("r_w")).value
        blob = bytes(buf)
        pos = blob.find(bytes(ctypes.c_double(r_w)))
        assert pos > 0 and blob.count(bytes(ctypes.c_double(r_w))) == 1
        bad = blob[:pos] + bytes(ctypes.c_double(0.0)) + blob[pos + 8:]
        new = fmi2FMUstate()
        assert inst.status_of("fmi2DeSerializeFMUstate",
                              (ctypes.c_char * len(bad)).from_buffer_copy(bad), len(bad),
                              ctypes.byref(new)) == FMI2_ERROR
        assert "FMU state holds 'r_w' = 0, which must be > 0" in inst.errors()[-1]
    finally:
        inst.slave.freeInstance()


def test_master_integer_limits_answer_first_with_their_line():
    """scenario.table_n above its declared 64: the master's located error, before any FMU
    call (the FMU would refuse it too, with its own message)."""
    from test_master_toyfmu import project_ssp

    from verifier.master import simulate
    from verifier.scenario import scenario_from_text
    text = "scenario:\n  duration: 0.01 s\n  parameters:\n    scenario.table_n: 65\n"
    with pytest.raises(InputError) as info:
        simulate(scenario_from_text(text, "s.yaml"), ssp=project_ssp())
    assert (info.value.file, info.value.line) == ("s.yaml", 4)
    assert "scenario.table_n = 65 is above its declared maximum 64" in info.value.message
    assert "modelDescription.xml" not in info.value.message    # not the FMU's refusal


def test_a_real_out_of_range_is_the_fmus_message_at_its_line():
    from test_master_toyfmu import project_ssp

    from verifier.master import simulate
    from verifier.scenario import scenario_from_text
    text = "scenario:\n  duration: 0.01 s\n  parameters:\n    sensors.sample_period: 0 s\n"
    with pytest.raises(InputError) as info:
        simulate(scenario_from_text(text, "s.yaml"), ssp=project_ssp())
    assert (info.value.file, info.value.line) == ("s.yaml", 4)
    assert ("'sample_period' = 0 is out of range: sample_period must be > 0"
            in info.value.message)
