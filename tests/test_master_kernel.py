"""The compiled stepping kernel against the Python reference loop: the shipped scenarios (and
toy systems for Jacobi, explicit orders, unit conversions and an FMU error) run both ways
give byte-identical logs outside the wall-clock record.

The two loops share only the plan (buffers and routes) and the observers; the FMU calls, the
routes, the status checks and the stop are made once in C and once in Python, so equal bytes
say they make the same calls in the same order with the same values."""

from __future__ import annotations

import ctypes
from pathlib import Path

import pytest

from test_master_toy import LOOP
from test_master_toyfmu import toy_ssp
from verifier.errors import InputError
from verifier.master import simulate
from verifier.master import kernel as ckernel
from verifier.requirements.digest import log_content_sha256
from verifier.scenario import Scenario

SHIPPED = sorted((Path(__file__).resolve().parents[1] / "requirements").glob("*.yaml"))


def _both(tmp_path, name, *args, **kwargs):
    out = {}
    for kernel in ("python", "c"):
        log = tmp_path / f"{name}-{kernel}.mcap"
        r = simulate(*args, log=log, kernel=kernel, **kwargs)
        out[kernel] = (r, log_content_sha256(log), log.stat().st_size)
    return out


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_scenarios_identical_logs(tmp_path, path):
    runs = _both(tmp_path, path.stem, path, record=False)
    (rp, dp, sp), (rc, dc, sc) = runs["python"], runs["c"]
    assert rp.status == rc.status and rp.steps == rc.steps and rp.steps > 0
    assert sp == sc
    assert dp == dc


def test_shipped_scenario_falls_in_both(tmp_path):
    # the actuator-limited 10 N push makes the vehicle fall: the declared stop output ends
    # both loops at the same step
    path = [p for p in SHIPPED if p.stem == "sensor_ranges_actuator_limited"][0]
    runs = _both(tmp_path, "fall", path, record=False)
    assert runs["python"][0].status == runs["c"][0].status == "fallen"
    assert runs["python"][0].steps == runs["c"][0].steps < 10000


def test_jacobi_identical(tmp_path):
    path = SHIPPED[0]
    runs = _both(tmp_path, "jacobi", path, scheme="jacobi", duration=2.0, record=False)
    assert runs["python"][1] == runs["c"][1]


def test_explicit_order_identical(tmp_path):
    path = [p for p in SHIPPED if p.stem == "sine_tracking"][0]
    runs = _both(tmp_path, "order", path, order="controller,plant,sensors,scenario",
                 duration=2.0, record=False)
    assert runs["python"][1] == runs["c"][1]


@pytest.mark.parametrize("scheme", ["gauss-seidel", "jacobi"])
def test_toy_error_and_unit_conversion_identical(tmp_path, scheme):
    # an integrator in m feeding a gain in cm (a factor route), Integer and Boolean routes,
    # and fmi2Error from the controller at t = 0.2 s
    links = LOOP + [("plant", "y", "meter", "u")]
    ssp = toy_ssp(tmp_path, {"plant": "integrator", "ctrl": "sampled",
                             "meter": ("sampled", {"unit": "cm"})}, links,
                  parameters={"plant.x0": 1.0, "ctrl.k": -20.0, "ctrl.fail_time": 0.2})
    runs = _both(tmp_path, scheme, Scenario(duration=0.5, step=1e-3), ssp=ssp, scheme=scheme)
    rp, rc = runs["python"][0], runs["c"][0]
    assert rp.status == rc.status == "error"
    assert rp.message == rc.message and "fmi2DoStep" in rc.message
    assert rp.steps == rc.steps == 200
    assert runs["python"][1] == runs["c"][1]
    for name in rp.signals:
        assert rp[name].values.tobytes() == rc[name].values.tobytes(), name


def test_unknown_kernel_is_an_input_error():
    with pytest.raises(InputError, match="unknown kernel 'fortran'"):
        simulate(Scenario(duration=0.01), kernel="fortran")


def test_breadcrumb_is_idle_between_calls():
    assert ckernel.where() == (-1, -1)
    # the two ints sit in the library's data: a crash handler reads them by address
    arr = (ctypes.c_int * 2).in_dll(ckernel.load(), "vk_where")
    assert ctypes.addressof(arr) != 0


def test_fmu_ending_the_simulation_identical(tmp_path):
    # fmi2Discard with fmi2Terminated (tests/fmus/stair.c): the same clean end in both
    from c_fmus import build_c_fmu, single_ssp
    fmu = build_c_fmu("stair", tmp_path)
    ssp = single_ssp(fmu, "stair", tmp_path / "Stair.ssp")
    runs = _both(tmp_path, "stair", ssp=ssp, duration=10.0, step=1e-3)
    rp, rc = runs["python"][0], runs["c"][0]
    assert rp.status == rc.status == "terminated" and rp.message == rc.message
    assert runs["python"][1] == runs["c"][1]


def test_declared_stop_output(tmp_path):
    # the stop condition is any declared Boolean output, here the toy gain's "positive"
    # (y = -20 x > 0 with x0 = -1: true from the start, so both loops stop at once)
    ssp = toy_ssp(tmp_path, {"plant": "integrator", "ctrl": "sampled"}, LOOP,
                  parameters={"plant.x0": -1.0, "ctrl.k": -20.0})
    runs = _both(tmp_path, "stop", Scenario(duration=0.5, step=1e-3), ssp=ssp,
                 stop_when="ctrl.positive")
    rp, rc = runs["python"][0], runs["c"][0]
    assert rp.status == rc.status == "stopped" and rp.steps == rc.steps
    assert rc.message.startswith("ctrl.positive became true at t = ")
    assert runs["python"][1] == runs["c"][1]
    with pytest.raises(InputError, match="did you mean 'positive'"):
        simulate(Scenario(duration=0.01), ssp=ssp, stop_when="ctrl.positiv")
