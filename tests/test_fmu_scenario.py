"""Scenario FMU: every setpoint kind against its formula, the push pulse, parameter errors."""

from __future__ import annotations

import numpy as np
import pytest
from test_fmu_support import FMI2_ERROR, Instance, built_fmus


@pytest.fixture(scope="module")
def scenario_fmu():
    return built_fmus()[0]["Scenario"]


def run(path, n=400, h=5e-3, **params):
    inst = Instance(path, "scenario")
    try:
        inst.init(**params)
        return inst.run(["x_ref", "push_force"], n, h)
    finally:
        inst.close()


@pytest.mark.parametrize("params, formula", [
    (dict(setpoint_kind=0, value=0.7), lambda t: np.full_like(t, 0.7)),
    (dict(setpoint_kind=1, step_time=0.5, initial=-0.2, final=1.0),
     lambda t: np.where(t < 0.5, -0.2, 1.0)),
    (dict(setpoint_kind=2, offset=0.1, amplitude=0.5, period=0.8, phase=0.3),
     lambda t: 0.1 + 0.5 * np.sin(2 * np.pi * t / 0.8 + 0.3)),
    (dict(setpoint_kind=3, initial=0.2, ramp_start=0.4, slope=-0.5),
     lambda t: 0.2 - 0.5 * np.maximum(0.0, t - 0.4)),
], ids=["constant", "step", "sine", "ramp"])
def test_setpoint_kinds(scenario_fmu, params, formula):
    r = run(scenario_fmu, **params)
    np.testing.assert_allclose(r["x_ref"], formula(r["time"]), rtol=1e-12, atol=1e-12)


def test_table_interpolates_linearly_and_holds_beyond_the_ends(scenario_fmu):
    pts_t, pts_x = [0.3, 0.8, 0.8, 1.5], [0.0, 1.0, 0.5, -0.5]  # includes a jump at 0.8 s
    params = dict(setpoint_kind=4, table_n=4,
                  **{f"table_t_{i + 1}": t for i, t in enumerate(pts_t)},
                  **{f"table_x_{i + 1}": x for i, x in enumerate(pts_x)})
    r = run(scenario_fmu, **params)
    t = r["time"]
    after_jump = t >= 0.8
    expected = np.where(after_jump, np.interp(t, pts_t[2:], pts_x[2:]),
                        np.interp(t, pts_t[:2], pts_x[:2]))
    np.testing.assert_allclose(r["x_ref"], expected, atol=1e-12)
    assert r["x_ref"][0] == 0.0 and r["x_ref"][-1] == -0.5


def test_push_is_a_rectangular_pulse_at_the_current_time(scenario_fmu):
    r = run(scenario_fmu, n=100, h=1e-3, push_time=0.02, push_duration=0.05, push_amplitude=4.0)
    t = r["time"]
    on = (t >= 0.02) & (t < 0.02 + 0.05)  # the same comparison at the same float times
    np.testing.assert_array_equal(r["push_force"], np.where(on, 4.0, 0.0))
    # impulse seen by a plant that holds the force over each 1 ms step: 4 N x 50 ms
    assert r["push_force"][:-1].sum() * 1e-3 == pytest.approx(0.2)


@pytest.mark.parametrize("params, message", [
    (dict(setpoint_kind=4, table_n=0), "needs table_n >= 1"),
    (dict(setpoint_kind=4, table_n=2, table_t_1=1.0, table_t_2=0.5), "must not decrease"),
])
def test_bad_parameters_are_reported(scenario_fmu, params, message):
    inst = Instance(scenario_fmu, "bad")
    inst.slave.setupExperiment(startTime=0.0)
    inst.set(**params)
    inst.slave.enterInitializationMode()
    assert inst.status_of("fmi2ExitInitializationMode") == FMI2_ERROR
    assert any(message in m for m in inst.errors())
    inst.slave.freeInstance()


def _count_on_grid(start: str, duration: str, step: str, n: int) -> int:
    """Grid points k h (k < n) in [start, start + duration), in exact decimal arithmetic."""
    from fractions import Fraction
    a, d, h = Fraction(start), Fraction(duration), Fraction(step)
    return sum(1 for k in range(n) if a <= k * h < a + d)


@pytest.mark.parametrize("duration", ["0.1", "0.05", "0.0125"])
def test_push_lasts_its_duration_on_the_grid_at_every_start_time(scenario_fmu, duration):
    """A push on the 1 ms grid is on for exactly duration/h points at every start time, in the
    FMU stepped as the master steps it (t_k = k h, the FMU time t_k + h) and in the Python
    Push.value at the same t_k - the two give the same pulse point for point. The truth is
    exact decimal arithmetic. (Before, 1.099 + 0.001 < 1.1 added a 101st step at 1 s.)"""
    from verifier.scenario import Push
    h, n = 1e-3, 0
    rng = np.random.default_rng(12)
    starts = sorted({f"{k * 1e-3:.3f}" for k in
                     [1000, 5000, 1, 999, 2047, *rng.integers(0, 9000, 40)]})
    for start in starts:
        n = int(round((float(start) + float(duration)) / h)) + 5
        inst = Instance(scenario_fmu, "scenario")
        try:
            inst.init(push_time=float(start), push_duration=float(duration), push_amplitude=4.0)
            force = [inst.get("push_force")]
            for k in range(n - 1):
                inst.slave.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
                force.append(inst.get("push_force"))
        finally:
            inst.close()
        force = np.array(force)
        expected = _count_on_grid(start, duration, "0.001", n)
        assert expected == int(np.ceil(float(duration) / h - 1e-9))
        assert np.count_nonzero(force) == expected, f"push at {start} s"
        py = Push(time=float(start), force=4.0, duration=float(duration)).value(np.arange(n) * h)
        np.testing.assert_array_equal(force, py, err_msg=f"push at {start} s")
