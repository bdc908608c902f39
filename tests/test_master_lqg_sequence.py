"""The closed loop runs the discrete LQG the design specifies, sample by sample from sample 0:
a reference discrete LQG loop written here (numpy, from the design's matrices and the
vehicle's sensor constants) is driven by the logged controller inputs, and its estimate and
torque must be the logged ones at every communication point, and its torque must reach the
plant.

Under Gauss-Seidel (plant, scenario, sensors, controller) sample k uses the readings at t_k
and its torque acts over [t_k, t_k+1): sample 0 is taken in initialization mode from the
initial readings and its prediction is the prior of sample 1 (it used to be dropped, the
estimator restarting from xhat0 with the readings at t_1). Under Jacobi, sample k+1 uses the
readings held from t_k (the scheme's one-step delay)."""

from __future__ import annotations

import numpy as np
import pytest
from test_master_toyfmu import project_ssp

from verifier.design import design_controller
from verifier.master import simulate
from verifier.scenario import scenario_from_text
from verifier.vehicle import load_vehicle

XHAT = ["xhat_x_t", "xhat_theta", "xhat_x_t_dot", "xhat_theta_dot"]

SCENARIO = """
scenario:
  duration: 0.3 s
  initial_state: {theta: 30 deg}
  setpoint: {kind: sine, amplitude: 0.2 m, period: 4 s}
"""


def reference_lqg(y, x_ref, design, lag: int):
    """xhat_k|k and u_k of the discrete LQG for measurements ``y[k]`` from xhat0 = 0:
    xhat = xpred + M (y - C xpred); u = -K (xhat - [x_ref, 0, 0, 0]); xpred = Ad xhat + Bd u.
    ``lag``: sample k >= 1 uses the measurement of row k - lag (0 Gauss-Seidel, 1 Jacobi)."""
    M, C, K = np.asarray(design.M), np.asarray(design.C), np.asarray(design.K).reshape(4)
    Ad, Bd = np.asarray(design.Ad), np.asarray(design.Bd).reshape(4)
    xpred = np.zeros(4)
    xh, us = [], []
    for k in range(len(y)):
        row = 0 if k == 0 else k - lag
        xhat = xpred + M @ (y[row] - C @ xpred)
        u = -K @ (xhat - np.array([x_ref[row], 0.0, 0.0, 0.0]))
        xpred = Ad @ xhat + Bd * u
        xh.append(xhat)
        us.append(u)
    return np.array(xh), np.array(us)


@pytest.mark.parametrize("scheme,lag", [("gauss-seidel", 0), ("jacobi", 1)])
def test_estimator_sequence_is_the_reference_lqg_from_sample_zero(scheme, lag):
    v = load_vehicle()
    design = design_controller(v)
    r = simulate(scenario_from_text(SCENARIO), ssp=project_ssp(), scheme=scheme)
    assert r.status == "completed"
    c = {name: r[f"controller.{name}"].values for name in
         ("encoder_counts", "gyro_raw", "accel_x_raw", "accel_z_raw", "x_ref", "torque_cmd",
          *XHAT)}
    sa = v.accel_sensitivity
    y = np.stack([v.r_w * c["encoder_counts"] * v.encoder_resolution / v.gear_ratio,
                  np.arctan2(-c["accel_x_raw"] / sa, c["accel_z_raw"] / sa),
                  c["gyro_raw"] / v.gyro_sensitivity], axis=1)
    xh_ref, u_ref = reference_lqg(y, c["x_ref"], design, lag)
    xh = np.stack([c[n] for n in XHAT], axis=1)
    np.testing.assert_allclose(xh, xh_ref, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(c["torque_cmd"], u_ref, rtol=1e-9, atol=1e-12)
    # the plant gets u_k at t_k (Gauss-Seidel: no added latency)
    np.testing.assert_array_equal(r["plant.torque_cmd"].values, c["torque_cmd"])
    if scheme == "gauss-seidel":
        # the 30 deg start is seen at sample 0: the estimate after it is the update of the
        # initial readings, and sample 1 builds on it (not M y_1 from xhat0 = 0)
        assert abs(xh[1, 1] - (np.asarray(design.M) @ y[1])[1]) > 1e-3
        assert xh[0, 1] == pytest.approx((np.asarray(design.M) @ y[0])[1], rel=1e-12)
