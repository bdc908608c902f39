"""Controller FMU: conversions, convergence of the estimate, u = -K (xhat - x_ref), sampling."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_fmu_support import Instance, built_fmus, run_fresh

from verifier.design import design_controller

XHAT = ["xhat_x_t", "xhat_theta", "xhat_x_t_dot", "xhat_theta_dot"]
Y = ["y_x", "y_theta", "y_theta_dot"]


@pytest.fixture(scope="module")
def controller_fmu():
    return built_fmus()[0]["Controller"]


@pytest.fixture(scope="module")
def design(v):
    return design_controller(v)


def counts_of(state, v):
    """Noiseless sensor readings of a state [x_t, theta, x_t_dot, theta_dot] at rest."""
    x_t, theta, _, theta_dot = state
    phi_m = v.gear_ratio * (x_t / v.r_w - theta)
    return dict(encoder_counts=round(phi_m / v.encoder_resolution),
                gyro_raw=round(theta_dot * v.gyro_sensitivity),
                accel_x_raw=round(-v.g * math.sin(theta) * v.accel_sensitivity),
                accel_z_raw=round(v.g * math.cos(theta) * v.accel_sensitivity))


def run_controller(path, n, h, inputs=None, **start):
    return run_fresh(path, "controller", ["torque_cmd"] + XHAT + Y, n, h, inputs, **start)


def test_measurement_conversions(controller_fmu, v):
    raw = dict(encoder_counts=-1234, gyro_raw=2345, accel_x_raw=-4000, accel_z_raw=15000)
    r = run_controller(controller_fmu, 1, 1e-3, **raw)
    assert r["y_x"][-1] == pytest.approx(v.r_w * -1234 * v.encoder_resolution / v.gear_ratio,
                                         rel=1e-15)
    assert r["y_theta"][-1] == pytest.approx(math.atan2(4000, 15000), rel=1e-15)
    assert r["y_theta_dot"][-1] == pytest.approx(2345 / v.gyro_sensitivity, rel=1e-15)


def test_estimate_converges_to_a_known_constant_state(controller_fmu, v, design):
    """Upright at rest at x_t = x_ref: an equilibrium, so the filter must converge to it from
    a wrong initial estimate."""
    raw = counts_of([0.0, 0.0, 0.0, 0.0], v)
    raw["encoder_counts"] = 1000
    x_t = v.r_w * 1000 * v.encoder_resolution / v.gear_ratio  # exactly representable
    r = run_controller(controller_fmu, 2000, 1e-3, x_ref=x_t, xhat0_theta=0.05,
                       xhat0_x_t_dot=0.2, **raw)
    truth = [x_t, 0.0, 0.0, 0.0]
    err0 = max(abs(r[n][0] - t) for n, t in zip(XHAT, truth))
    err = max(abs(r[n][-1] - t) for n, t in zip(XHAT, truth))
    assert err0 > 1e-2 and err < 1e-6
    assert abs(r["torque_cmd"][-1]) < 1e-6


def test_lqg_recursion_and_torque_law_match_python(controller_fmu, v, design):
    """Every sample: xhat = xpred + M (y - C xpred), u = -K (xhat - x_ref), xpred = Ad xhat + Bd u,
    on arbitrary (inconsistent) readings and a moving setpoint."""
    rng = np.random.default_rng(0)
    n = 300
    enc = np.cumsum(rng.integers(-3, 4, n + 1))
    gyro = rng.integers(-2000, 2000, n + 1)
    ax = rng.integers(-3000, 3000, n + 1)
    az = 16000 + rng.integers(-500, 500, n + 1)
    xref = 0.1 * np.sin(np.arange(n + 1) / 40)

    def inputs(k, t):
        return dict(encoder_counts=int(enc[k]), gyro_raw=int(gyro[k]), accel_x_raw=int(ax[k]),
                    accel_z_raw=int(az[k]), x_ref=float(xref[k]))

    # sample 0 is taken in initialization mode on the readings at t0; the step from t_k
    # takes sample k+1 on the readings set before it (those at t_k+1, as Gauss-Seidel gives)
    start = inputs(0, 0.0)
    r = run_controller(controller_fmu, n, 1e-3, lambda k, t: inputs(k + 1, t), **start)
    xpred = np.zeros(4)
    for k in range(n + 1):
        y = np.array([v.r_w * enc[k] * v.encoder_resolution / v.gear_ratio,
                      math.atan2(-ax[k] / v.accel_sensitivity, az[k] / v.accel_sensitivity),
                      gyro[k] / v.gyro_sensitivity])
        xhat = xpred + design.M @ (y - design.C @ xpred)
        u = -design.K @ (xhat - np.array([xref[k], 0, 0, 0]))
        xpred = design.Ad @ xhat + design.Bd * u
        # sample k is recorded at index k
        np.testing.assert_allclose([r[name][k] for name in XHAT], xhat, rtol=1e-9,
                                   atol=1e-12)
        assert r["torque_cmd"][k] == pytest.approx(u, rel=1e-9, abs=1e-12)
    # the torque is -K (xhat - x_ref) of the estimate the FMU itself reports, at every sample
    xh = np.stack([r[name] for name in XHAT], axis=1)
    np.testing.assert_allclose(r["torque_cmd"],
                               -(xh - np.outer(xref, [1, 0, 0, 0])) @ design.K,
                               rtol=1e-12, atol=1e-14)


def test_initialization_sample_follows_the_latest_inputs(controller_fmu):
    """In initialization mode sample 0 is taken again from xhat0 whenever the inputs change
    (idempotent): the same inputs give the same outputs, whatever was set before."""
    inst = Instance(controller_fmu, "controller")
    try:
        inst.slave.setupExperiment(startTime=0.0)
        inst.slave.enterInitializationMode()
        inst.set(encoder_counts=50, gyro_raw=100)
        first = [inst.get(n) for n in ["torque_cmd"] + XHAT]
        inst.set(encoder_counts=70, gyro_raw=-300)
        other = [inst.get(n) for n in ["torque_cmd"] + XHAT]
        inst.set(encoder_counts=50, gyro_raw=100)
        again = [inst.get(n) for n in ["torque_cmd"] + XHAT]
        inst.slave.exitInitializationMode()
        after = [inst.get(n) for n in ["torque_cmd"] + XHAT]
    finally:
        inst.close()
    assert first == again == after and other != first


def test_full_state_mode_uses_the_true_state(controller_fmu, design):
    state = dict(x_t=0.1, theta=0.02, x_t_dot=-0.3, theta_dot=0.4)
    r = run_controller(controller_fmu, 3, 1e-3, full_state=True, x_ref=0.25, **state)
    x = np.array(list(state.values())) - np.array([0.25, 0, 0, 0])
    assert r["torque_cmd"][-1] == pytest.approx(-design.K @ x, rel=1e-14)
    assert [r[n][-1] for n in XHAT] == list(state.values())


def test_torque_is_held_between_samples(controller_fmu):
    """period 2 ms with 1 ms steps: a new command only every second step."""
    gyro = lambda k, t: dict(gyro_raw=100 * (k + 1))
    r = run_controller(controller_fmu, 10, 1e-3, gyro, period=2e-3)
    u = r["torque_cmd"][:10]      # index k: t = k ms
    # samples at 0 (initialization), 2, 4 ms (the steps ending there) hold for two steps
    assert np.all(u[1::2] == u[0::2])
    assert np.all(np.diff(u[0::2]) != 0)
