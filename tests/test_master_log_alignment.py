"""Every value logged at t_k is the value at t_k: for every connection src -> dst of the
system the logged input of dst equals the logged output of src at the same timestamp, under
the derived Gauss-Seidel order, Jacobi and an explicit order - while the dynamics stay those
of each scheme (test_master_toy, test_master_closed_loop)."""

from __future__ import annotations

import numpy as np
import pytest

from test_master_toyfmu import project_ssp, toy_ssp
from verifier.log import read_log
from verifier.master import simulate
from verifier.scenario import Scenario, scenario_from_text
from verifier.system import read_ssp

LOOP = [("plant", "y", "ctrl", "u"), ("ctrl", "y", "plant", "u"),
        ("ctrl", "steps", "plant", "iu"), ("ctrl", "positive", "plant", "bu")]

CLOSED = """
scenario:
  duration: 0.5 s
  initial_state: {theta: 3 deg}
  setpoint: {kind: sine, amplitude: 0.2 m, period: 4 s}
  push: {time: 0.1 s, force: 2 N, duration: 0.05 s}
"""


@pytest.fixture(scope="module")
def loop_ssp(tmp_path_factory):
    return toy_ssp(tmp_path_factory.mktemp("align"), {"plant": "integrator", "ctrl": "sampled"},
                   LOOP, parameters={"plant.x0": 1.0, "ctrl.k": -20.0})


def _check_aligned(ssp, log_path, result, tmp_path):
    data = read_log(log_path)
    system = read_ssp(ssp, tmp_path / "ssp")
    assert system.connections
    for c in system.connections:
        src, dst = data[c.start], data[c.end]
        np.testing.assert_array_equal(src.t, dst.t)
        assert c.factor == 1.0 and c.offset == 0.0
        np.testing.assert_array_equal(dst.values, src.values, err_msg=f"{c.start} -> {c.end}")
        # the in-memory result is labelled the same way as the log
        np.testing.assert_array_equal(result[c.end].values, dst.values)


@pytest.mark.parametrize("kwargs", [{"scheme": "gauss-seidel"}, {"scheme": "jacobi"},
                                    {"order": ["ctrl", "plant"]}])
def test_toy_loop_inputs_equal_source_outputs(loop_ssp, tmp_path, kwargs):
    log = tmp_path / "toy.mcap"
    r = simulate(Scenario(duration=0.2), ssp=loop_ssp, log=log, **kwargs)
    assert r.status == "completed"
    _check_aligned(loop_ssp, log, r, tmp_path)


@pytest.mark.parametrize("scheme", ["gauss-seidel", "jacobi"])
def test_closed_loop_inputs_equal_source_outputs(tmp_path, scheme):
    ssp = project_ssp()
    log = tmp_path / "loop.mcap"
    r = simulate(scenario_from_text(CLOSED), ssp=ssp, log=log, scheme=scheme)
    assert r.status == "completed"
    _check_aligned(ssp, log, r, tmp_path)
    # the signal the sensors read is not constant, so a shift would show
    assert np.ptp(r["plant.imu_omega"].values) > 0.01


def test_stop_mid_run_keeps_the_alignment(tmp_path):
    ssp = project_ssp()
    log = tmp_path / "fall.mcap"
    r = simulate(scenario_from_text("scenario:\n  duration: 5 s\n  initial_state: "
                                    "{theta: 60 deg}\n"), ssp=ssp, log=log)
    assert r.status == "fallen" and r.end_time < 5.0
    _check_aligned(ssp, log, r, tmp_path)
