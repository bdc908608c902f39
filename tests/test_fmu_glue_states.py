"""The glue's failure states (FMI 2.0, section 4.2.4, CS state machine): a toy model built
with the project's generator and glue returns Discard, Error or Fatal on demand, or asks to
end the simulation, and every transition is checked - the state reached (through the calls
FMI 2.0 allows there and the ones it refuses), the time, and the status functions."""

from __future__ import annotations

import ctypes
from pathlib import Path

import pytest
from fmpy.fmi2 import fmi2LastSuccessfulTime, fmi2Terminated
from test_fmu_support import Instance

FMI2_OK, FMI2_DISCARD, FMI2_ERROR, FMI2_FATAL = 0, 2, 3, 4

MODEL_C = r"""
/* Test model: y = u; clock = the FMU time. fmi2DoStep from t >= fatal_at / error_at /
 * discard_at returns that status (before changing anything); the step that reaches end_at
 * completes and asks to end the simulation (Discard + fmi2Terminated). */
#include "fmu_glue.h"

fmi2Status model_init(ModelInstance *m) { (void)m; return fmi2OK; }

fmi2Status model_step(ModelInstance *m, fmi2Real t, fmi2Real h)
{
    const double eps = 1e-9;
    if (t >= m->v.fatal_at - eps) {
        fmu_log(m, fmi2Fatal, "injected fatal error at t = %g s", t);
        return fmi2Fatal;
    }
    if (t >= m->v.error_at - eps) {
        fmu_log(m, fmi2Error, "injected error at t = %g s", t);
        return fmi2Error;
    }
    if (t >= m->v.discard_at - eps) {
        fmu_log(m, fmi2Discard, "step from t = %g s refused", t);
        return fmi2Discard;
    }
    if (t + h >= m->v.end_at - eps) {
        m->terminated = 1;
        return fmi2Discard;
    }
    return fmi2OK;
}

void model_outputs(ModelInstance *m) { m->v.y = m->v.u; m->v.clock = m->time; }
"""


def states_fmu(out_dir: Path) -> Path:
    from verifier.fmubuild import ModelSpec, build_fmu
    from verifier.fmubuild.spec import output, param, real_input

    never = 1e300
    spec = ModelSpec(
        model_identifier="States", model_name="States",
        description="Test component returning Discard, Error or Fatal on demand",
        variables=(
            real_input("u", 0.0, "m", "Any signal"),
            param("discard_at", never, "s", "fmi2DoStep from this time returns fmi2Discard"),
            param("error_at", never, "s", "fmi2DoStep from this time returns fmi2Error"),
            param("fatal_at", never, "s", "fmi2DoStep from this time returns fmi2Fatal"),
            param("end_at", never, "s", "the step reaching this time ends the simulation"),
            output("y", "m", "u, passed through", depends=("u",), initial_depends=("u",)),
            output("clock", "s", "Time the FMU is at"),
        ))
    spec.check()
    model_dir = Path(out_dir) / "states_model"
    model_dir.mkdir(parents=True, exist_ok=True)
    (model_dir / "model.c").write_text(MODEL_C)
    return build_fmu(spec, model_dir, Path(out_dir))


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    return states_fmu(tmp_path_factory.mktemp("states"))


def _real_status(inst, kind):
    v = ctypes.c_double()
    st = inst.status_of("fmi2GetRealStatus", kind, ctypes.byref(v))
    return st, v.value


def _bool_status(inst, kind):
    v = ctypes.c_int()
    st = inst.status_of("fmi2GetBooleanStatus", kind, ctypes.byref(v))
    return st, v.value


def _do_step(inst, t, h=0.1):
    return inst.status_of("fmi2DoStep", ctypes.c_double(t), ctypes.c_double(h), 1)


def _set_u(inst, value):
    vr = (ctypes.c_uint * 1)(inst.vr("u"))
    return inst.status_of("fmi2SetReal", vr, 1, (ctypes.c_double * 1)(value))


def _get(inst, name):
    vr = (ctypes.c_uint * 1)(inst.vr(name))
    out = (ctypes.c_double * 1)()
    return inst.status_of("fmi2GetReal", vr, 1, out), out[0]


def test_discard_enters_step_failed_without_advancing_time(fmu):
    inst = Instance(fmu, "d").init(discard_at=0.2)
    try:
        assert _do_step(inst, 0.0) == FMI2_OK and _do_step(inst, 0.1) == FMI2_OK
        assert _do_step(inst, 0.2) == FMI2_DISCARD
        assert _real_status(inst, fmi2LastSuccessfulTime) == (FMI2_OK, pytest.approx(0.2))
        assert _bool_status(inst, fmi2Terminated) == (FMI2_OK, 0)
        # stepFailed: outputs can be read (still those at 0.2), nothing can be set or stepped
        assert _get(inst, "clock") == (FMI2_OK, pytest.approx(0.2))
        assert _set_u(inst, 1.0) == FMI2_ERROR
        assert "not allowed in state stepFailed" in inst.errors()[-1]
    finally:
        inst.close()
    inst = Instance(fmu, "d2").init(discard_at=0.2)
    try:
        _do_step(inst, 0.0), _do_step(inst, 0.1)
        assert _do_step(inst, 0.2) == FMI2_DISCARD
        assert _do_step(inst, 0.2) == FMI2_ERROR      # a step is not allowed in stepFailed
        assert "not allowed in state stepFailed" in inst.errors()[-1]
    finally:
        inst.close()
    # stepFailed -> terminated through fmi2Terminate, as FMI 2.0 allows
    inst = Instance(fmu, "d3").init(discard_at=0.0)
    try:
        assert _do_step(inst, 0.0) == FMI2_DISCARD
        assert inst.status_of("fmi2Terminate") == FMI2_OK
        # terminated (not by an error): the status functions still answer
        assert _real_status(inst, fmi2LastSuccessfulTime) == (FMI2_OK, pytest.approx(0.0))
        assert _do_step(inst, 0.0) == FMI2_ERROR
        assert "not allowed in state terminated" in inst.errors()[-1]
    finally:
        inst.close()


def test_set_fmu_state_leaves_step_failed(fmu):
    from fmpy.fmi2 import fmi2FMUstate
    inst = Instance(fmu, "s").init(discard_at=0.2)
    try:
        _do_step(inst, 0.0)
        state = fmi2FMUstate()
        assert inst.status_of("fmi2GetFMUstate", ctypes.byref(state)) == FMI2_OK
        _do_step(inst, 0.1)
        assert _do_step(inst, 0.2) == FMI2_DISCARD
        assert inst.status_of("fmi2SetFMUstate", state) == FMI2_OK
        assert _real_status(inst, fmi2LastSuccessfulTime)[1] == pytest.approx(0.1)
        assert _set_u(inst, 2.0) == FMI2_OK and _do_step(inst, 0.1) == FMI2_OK  # stepComplete
        assert _get(inst, "y") == (FMI2_OK, 2.0)
        inst.status_of("fmi2FreeFMUstate", ctypes.byref(state))
    finally:
        inst.close()


def test_error_enters_the_error_state(fmu):
    """After fmi2Error the instance is terminated (issue: Error -> terminated, the Reference
    FMUs' shape) in FMI 2.0's error state: getters (for debugging), the FMU-state functions
    and fmi2Reset remain; no step, no fmi2Terminate, and - unlike after fmi2Terminate - no
    fmi2GetXXXStatus (FMI 2.0, 4.2.4, the co-simulation table)."""
    inst = Instance(fmu, "e").init(error_at=0.1)
    try:
        assert _do_step(inst, 0.0) == FMI2_OK
        assert _do_step(inst, 0.1) == FMI2_ERROR
        assert "injected error" in " ".join(inst.errors())
        assert _get(inst, "clock") == (FMI2_OK, pytest.approx(0.1))   # getters still work
        assert _do_step(inst, 0.1) == FMI2_ERROR
        assert "not allowed in state error" in inst.errors()[-1]
        assert _bool_status(inst, fmi2Terminated)[0] == FMI2_ERROR
        assert _real_status(inst, fmi2LastSuccessfulTime)[0] == FMI2_ERROR
        assert "fmi2GetRealStatus: not allowed in state error" in inst.errors()[-1]
        assert inst.status_of("fmi2Terminate") == FMI2_ERROR       # already terminated
        assert _set_u(inst, 1.0) == FMI2_ERROR
        assert inst.status_of("fmi2Reset") == FMI2_OK               # reset is allowed
        inst.init(error_at=1e300)
        assert _do_step(inst, 0.0) == FMI2_OK
    finally:
        inst.close()


def test_fatal_enters_fatal(fmu):
    inst = Instance(fmu, "f").init(fatal_at=0.1)
    try:
        assert _do_step(inst, 0.0) == FMI2_OK
        assert _do_step(inst, 0.1) == FMI2_FATAL
        # nothing but fmi2FreeInstance is allowed in the fatal state
        assert _get(inst, "clock")[0] == FMI2_ERROR
        assert "not allowed in state fatal" in inst.errors()[-1]
        assert inst.status_of("fmi2Reset") == FMI2_ERROR
        assert inst.status_of("fmi2Terminate") == FMI2_ERROR
    finally:
        inst.close()


def test_model_ends_the_simulation(fmu):
    inst = Instance(fmu, "t").init(end_at=0.3)
    try:
        assert _do_step(inst, 0.0) == FMI2_OK and _do_step(inst, 0.1) == FMI2_OK
        assert _bool_status(inst, fmi2Terminated) == (FMI2_OK, 0)
        assert _do_step(inst, 0.2) == FMI2_DISCARD
        assert _bool_status(inst, fmi2Terminated) == (FMI2_OK, 1)
        assert _real_status(inst, fmi2LastSuccessfulTime) == (FMI2_OK, pytest.approx(0.3))
        assert _get(inst, "clock") == (FMI2_OK, pytest.approx(0.3))   # the step was done
        assert inst.status_of("fmi2Terminate") == FMI2_OK
    finally:
        inst.close()


def test_master_ends_cleanly_when_a_glue_model_ends_the_simulation(fmu, tmp_path):
    """The same FMU in the master and in FMPy: both stop at the time it reached."""
    from c_fmus import single_ssp
    from fmpy import simulate_fmu

    from verifier.master import simulate
    ssp = single_ssp(fmu, "states", tmp_path / "States.ssp")
    run = simulate(ssp=ssp, duration=1.0, step=0.01, parameters={"states.end_at": "0.5 s"})
    ref = simulate_fmu(str(fmu), stop_time=1.0, step_size=0.01, output_interval=0.01,
                       start_values={"end_at": 0.5}, output=["clock"])
    assert run.status == "terminated" and run.end_time == pytest.approx(0.5)
    assert ref["time"][-1] == pytest.approx(0.5)
    assert list(run["states.clock"].values) == pytest.approx(list(ref["clock"]), abs=1e-12)
    # a Discard that is not an end is a failure of the run
    run = simulate(ssp=ssp, duration=1.0, step=0.01, parameters={"states.discard_at": "0.5 s"})
    assert run.status == "discard" and not run.ok and run.end_time == pytest.approx(0.5)
