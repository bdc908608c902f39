"""FMI 2.0 behaviour of the shared glue: state machine, argument checks, instances, FMU state."""

from __future__ import annotations

import ctypes

import fmpy
import numpy as np
import pytest
from fmpy.fmi2 import fmi2FMUstate, fmi2ValueReference
from test_fmu_support import FMI2_DISCARD, FMI2_ERROR, FMI2_OK, Instance, built_fmus

NAMES = ["Plant", "Sensors", "Controller", "Scenario", "PlantHiFi"]
WATCH = {"Plant": ["x_t", "theta", "theta_dot", "imu_ax"],
         "Sensors": ["gyro_raw", "accel_x_raw", "accel_z_raw", "encoder_counts"],
         "Controller": ["torque_cmd", "xhat_theta"],
         "Scenario": ["x_ref", "push_force"],
         # every effect on (the defaults): currents, slip, rotors in the play
         "PlantHiFi": ["x_t", "theta", "yaw_rate", "motor_current_1", "slip_velocity_1",
                       "rotor_angle_2", "imu_ax"]}
START = {"Plant": dict(theta0=0.1, torque_cmd=0.02),
         "Sensors": dict(imu_omega=0.3, imu_az=9.0, motor_angle=1.0, motor_speed=2.0),
         "Controller": dict(encoder_counts=40, gyro_raw=500, accel_x_raw=-300),
         "Scenario": dict(setpoint_kind=2, amplitude=0.5, period=0.3, push_time=0.05,
                          push_duration=0.02, push_amplitude=3.0),
         "PlantHiFi": dict(theta0=0.1, torque_cmd=0.02)}


@pytest.fixture(scope="module")
def fmus():
    return built_fmus()[0]


@pytest.mark.parametrize("name", NAMES)
def test_runs_standalone_in_fmpy_for_two_seconds(fmus, name):
    result = fmpy.simulate_fmu(str(fmus[name]), fmi_type="CoSimulation", stop_time=2.0,
                               output_interval=1e-3)
    assert result["time"][-1] == pytest.approx(2.0)
    assert len(result) == 2001


def _reals(inst, names):
    return [inst.get(n) for n in names]


@pytest.mark.parametrize("name", NAMES)
def test_two_instances_are_identical_and_independent(fmus, name):
    """Three instances stepped interleaved: the two with equal starts give the result of a
    solo run bit for bit, the third (other starts) does not disturb them."""
    solo = Instance(fmus[name], "solo").init(**START[name])
    ref = solo.run(WATCH[name], 100, 1e-3)
    solo.close()
    a = Instance(fmus[name], "a").init(**START[name])
    b = Instance(fmus[name], "b").init(**START[name])
    c = Instance(fmus[name], "c").init(**{k: 0 for k in START[name] if k != "period"})
    rec_a, rec_b, rec_c = [], [], []
    for _ in range(100):
        for inst, rec in ((a, rec_a), (c, rec_c), (b, rec_b)):
            inst.step(1e-3)
            rec.append(_reals(inst, WATCH[name]))
    for inst in (a, b, c):
        inst.close()
    expected = np.stack([ref[n][1:] for n in WATCH[name]], 1)
    np.testing.assert_array_equal(np.array(rec_a), expected)
    np.testing.assert_array_equal(np.array(rec_b), expected)
    assert np.any(np.array(rec_c) != expected)


@pytest.mark.parametrize("name", NAMES)
def test_get_set_fmu_state_continues_bit_identically(fmus, name):
    inst = Instance(fmus[name], "state").init(**START[name])
    inst.run(WATCH[name], 50, 1e-3)
    state = inst.slave.getFMUstate()
    t0 = inst.time
    first = inst.run(WATCH[name], 80, 1e-3)
    inst.slave.setFMUstate(state)
    inst.time = t0
    second = inst.run(WATCH[name], 80, 1e-3)
    for n in WATCH[name]:
        np.testing.assert_array_equal(first[n], second[n])
    # serialise, restore into a fresh instance, continue there
    blob = inst.slave.serializeFMUstate(state)
    inst.slave.freeFMUstate(state)
    fresh = Instance(fmus[name], "fresh")
    restored = fresh.slave.deSerializeFMUstate(blob)
    fresh.slave.setFMUstate(restored)
    fresh.slave.freeFMUstate(restored)
    fresh.time = t0
    third = fresh.run(WATCH[name], 80, 1e-3)
    for n in WATCH[name]:
        np.testing.assert_array_equal(first[n], third[n])
    inst.close()
    fresh.close()


def test_serialized_state_is_rejected_by_another_fmu(fmus):
    plant = Instance(fmus["Plant"], "p").init()
    blob = plant.slave.serializeFMUstate(plant.slave.getFMUstate())
    scen = Instance(fmus["Scenario"], "s").init()
    buf = (ctypes.c_char * len(blob)).from_buffer_copy(blob)
    state = fmi2FMUstate()
    assert scen.status_of("fmi2DeSerializeFMUstate", buf, len(blob),
                          ctypes.byref(state)) == FMI2_ERROR
    plant.close()
    scen.close()


def _vr(inst, name):
    return (fmi2ValueReference * 1)(inst.vr(name))


def test_calls_in_the_wrong_state_return_error_with_a_message(fmus):
    inst = Instance(fmus["Plant"], "wrong")
    real = (ctypes.c_double * 1)()
    # instantiated: no stepping, no exit, no reading
    assert inst.status_of("fmi2DoStep", 0.0, 1e-3, 1) == FMI2_ERROR
    assert "expected one of: stepComplete" in inst.errors()[-1]
    assert "fmi2DoStep" in inst.errors()[-1]
    inst.slave.reset()
    assert inst.status_of("fmi2ExitInitializationMode") == FMI2_ERROR
    inst.slave.reset()
    assert inst.status_of("fmi2GetReal", _vr(inst, "x_t"), 1, real) == FMI2_ERROR
    inst.slave.reset()
    assert inst.status_of("fmi2Terminate") == FMI2_ERROR
    # after an error only reset/free/getters: a later step is refused too
    assert inst.status_of("fmi2EnterInitializationMode") == FMI2_ERROR
    assert "state error" in inst.errors()[-1]
    inst.slave.reset()
    inst.init(theta0=0.2)
    assert inst.get("theta") == 0.2
    assert inst.status_of("fmi2SetupExperiment", 0, 0.0, 0.0, 0, 0.0) == FMI2_ERROR
    inst.slave.freeInstance()


def test_bad_arguments_return_error(fmus):
    inst = Instance(fmus["Plant"], "args").init()
    real = (ctypes.c_double * 1)(1.0)
    integer = (ctypes.c_int * 1)()

    def fresh():
        inst.slave.reset()
        inst.init()

    checks = [
        ("fmi2SetReal", (_vr(inst, "x_t"), 1, real), "cannot be set"),          # output
        ("fmi2SetReal", (_vr(inst, "m_b"), 1, real), "fixed parameter"),        # after init
        ("fmi2GetReal", ((fmi2ValueReference * 1)(9999), 1, real), "does not exist"),
        ("fmi2GetInteger", (_vr(inst, "x_t"), 1, integer), "not a Integer"),
        ("fmi2GetReal", (None, 1, real), "must not be NULL"),
        ("fmi2DoStep", (0.5, 1e-3, 1), "does not match the FMU time"),
        ("fmi2DoStep", (0.0, 0.0, 1), "must be finite and > 0"),
        ("fmi2DoStep", (0.0, -1e-3, 1), "must be finite and > 0"),
        ("fmi2GetDirectionalDerivative", (None, 0, None, 0, None, None), "not supported"),
        ("fmi2SetRealInputDerivatives", (None, 0, None, None), "not supported"),
        ("fmi2GetRealOutputDerivatives", (None, 0, None, None), "not supported"),
        ("fmi2GetString", (_vr(inst, "x_t"), 1, (ctypes.c_char_p * 1)()), "no String"),
    ]
    for fn, args, message in checks:
        assert inst.status_of(fn, *args) == FMI2_ERROR, fn
        assert message in inst.errors()[-1], (fn, inst.errors()[-1])
        fresh()
    # inputs may be set in step mode; a wrong time after correct steps is still caught
    inst.set(torque_cmd=0.01)
    inst.step(1e-3)
    assert inst.status_of("fmi2DoStep", 0.0, 1e-3, 1) == FMI2_ERROR
    inst.slave.freeInstance()


def test_invalid_parameter_is_refused_when_set(fmus):
    """A value outside the variable's declared range is refused by fmi2SetReal itself (the
    glue checks the bounds of the generated header), naming the variable, value and bound;
    nothing is set."""
    inst = Instance(fmus["Plant"], "param")
    inst.slave.setupExperiment(startTime=0.0)
    vr = (ctypes.c_uint * 2)(inst.vr("theta0"), inst.vr("max_step"))
    assert inst.status_of("fmi2SetReal", vr, 2, (ctypes.c_double * 2)(0.3, 0.0)) == FMI2_ERROR
    assert inst.errors()[-1] == ("fmi2SetReal: 'max_step' = 0 is out of range: max_step must "
                                 "be > 0 (the bound declared in modelDescription.xml); nothing "
                                 "was set")
    assert inst.get("theta0") == 0.0 and inst.get("max_step") == 1e-4   # readable in error
    inst.slave.freeInstance()


def test_parameters_that_relate_are_checked_at_initialization(fmus):
    """What no single bound can say stays in model.c: each value is in range, the table is
    not."""
    inst = Instance(fmus["Scenario"], "relation")
    inst.slave.setupExperiment(startTime=0.0)
    inst.set(setpoint_kind=4, table_n=2, table_t_1=1.0, table_t_2=0.5)
    inst.slave.enterInitializationMode()
    assert inst.status_of("fmi2ExitInitializationMode") == FMI2_ERROR
    assert any("table times must not decrease" in m for m in inst.errors())
    inst.slave.freeInstance()


def test_null_component_and_unknown_guid_do_not_crash(fmus):
    inst = Instance(fmus["Scenario"], "null")
    for fn, argtypes, args in [
            ("fmi2DoStep", [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int],
             (None, 0.0, 1e-3, 1)),
            ("fmi2EnterInitializationMode", [ctypes.c_void_p], (None,)),
            ("fmi2GetReal", [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p],
             (None, None, 1, None))]:
        raw = getattr(inst.slave.dll, fn)
        raw.argtypes, raw.restype = argtypes, ctypes.c_int
        assert raw(*args) == FMI2_ERROR, fn
    inst.close()
    from fmpy.fmi2 import FMU2Slave
    probe = Instance(fmus["Scenario"], "probe")
    folder = probe.folder
    probe.close()
    s = FMU2Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=folder,
                  modelIdentifier="Scenario", instanceName="bad")
    with pytest.raises(Exception):
        s.instantiate()  # fmi2Instantiate returns NULL for a foreign GUID


def test_status_queries(fmus):
    inst = Instance(fmus["Scenario"], "status").init()
    inst.step(1e-3)
    real = ctypes.c_double()
    boolean = ctypes.c_int(5)
    assert inst.status_of("fmi2GetRealStatus", 2, ctypes.byref(real)) == FMI2_OK  # last time
    assert real.value == pytest.approx(1e-3)
    assert inst.status_of("fmi2GetBooleanStatus", 3, ctypes.byref(boolean)) == FMI2_OK
    assert boolean.value == 0
    status = ctypes.c_int()
    assert inst.status_of("fmi2GetStatus", 0, ctypes.byref(status)) == FMI2_DISCARD
    inst.close()


def test_debug_logging_categories(fmus):
    inst = Instance(fmus["Scenario"], "log")
    cats = (ctypes.c_char_p * 1)(b"logCalls")
    assert inst.status_of("fmi2SetDebugLogging", 1, 1, cats) == FMI2_OK
    inst.init()
    inst.step(1e-3)
    assert any(c == "logCalls" and "fmi2DoStep" in m for _, c, m in inst.messages)
    bad = (ctypes.c_char_p * 1)(b"noSuchCategory")
    assert inst.status_of("fmi2SetDebugLogging", 1, 1, bad) == FMI2_ERROR
    assert "unknown log category" in inst.errors()[-1]
    inst.slave.freeInstance()


STATE_WORD = 12   # offset of the machine-state word in the serialized FMU state (after
#                   magic, version and size, three uint32)


@pytest.mark.parametrize("word", [1 | 4, 4 | 8, 2 | 4 | 32, 64, 0, -1, 1 << 20])
def test_serialized_state_with_an_invalid_state_word_is_rejected(fmus, word):
    plant = Instance(fmus["Plant"], "p").init()
    blob = bytearray(plant.slave.serializeFMUstate(plant.slave.getFMUstate()))
    assert int.from_bytes(blob[STATE_WORD:STATE_WORD + 4], "little") == 4  # stepComplete
    blob[STATE_WORD:STATE_WORD + 4] = word.to_bytes(4, "little", signed=True)
    fresh = Instance(fmus["Plant"], "fresh")
    buf = (ctypes.c_char * len(blob)).from_buffer_copy(bytes(blob))
    state = fmi2FMUstate()
    assert fresh.status_of("fmi2DeSerializeFMUstate", buf, len(blob),
                           ctypes.byref(state)) == FMI2_ERROR
    assert any("invalid machine state" in m for m in fresh.errors())
    # the fresh instance never became initialised: stepping it is still an error
    assert fresh.status_of("fmi2DoStep", 0.0, 1e-3, 1) == FMI2_ERROR
    plant.close()
    fresh.slave.freeInstance()


def test_serialized_state_with_one_live_state_bit_is_accepted(fmus):
    plant = Instance(fmus["Plant"], "p").init()
    blob = plant.slave.serializeFMUstate(plant.slave.getFMUstate())
    fresh = Instance(fmus["Plant"], "fresh")
    state = fresh.slave.deSerializeFMUstate(blob)
    fresh.slave.setFMUstate(state)
    fresh.slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
    plant.close()
    fresh.close()
