"""Plant FMU against the paper (Fig 2) and a scipy reference of the same equations.

The reference right-hand side is verifier.model.nonlinear.f (eq 21, written independently of
the C code) extended with the modulator state of eq 39 and the torque saturation.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from test_fmu_support import Instance, built_fmus, run_fresh

from verifier.model.nonlinear import f

STATES = ["x_t", "theta", "x_t_dot", "theta_dot"]


@pytest.fixture(scope="module")
def plant_fmu():
    return built_fmus()[0]["Plant"]


def reference(v, x0, t_end, cmd=0.0, push=0.0, push_model="force", t_eval=None):
    """solve_ivp of [x_t, theta, x_t_dot, theta_dot, T_m] with T_w = clamp(T_m)."""
    def rhs(t, x):
        tw = np.clip(x[4], -v.torque_max, v.torque_max)
        return np.concatenate([f(x[:4], tw, v, push, push_model), [(cmd - x[4]) / v.tau_m]])
    sol = solve_ivp(rhs, (0.0, t_end), list(x0) + [0.0], method="DOP853", rtol=1e-12,
                    atol=1e-13, t_eval=t_eval)
    assert sol.success
    return sol


def run_plant(path, n, h, **params):
    return run_fresh(path, "plant", STATES + ["torque", "fallen", "imu_ax", "imu_az",
                                              "motor_angle", "motor_speed", "wheel_angle",
                                              "wheel_speed", "wheel_speed_rpm",
                                              "gearbox_speed_rpm", "imu_omega"], n, h, **params)


def test_fig2_falls_and_settles_about_pi(plant_fmu):
    """Zero torque, theta0 = 0.1 rad, no ground: leaves theta = 0, swings about pi, settles."""
    r = run_plant(plant_fmu, 2000, 0.01, theta0=0.1, ground_contact=False)
    theta, x = r["theta"], r["x_t"]
    assert theta[0] == 0.1
    crossings = np.count_nonzero(np.diff(np.sign(theta - np.pi)) != 0)
    assert crossings >= 6                           # oscillates about the stable equilibrium
    assert abs(theta[-1] - np.pi) < 0.01            # and settles there by damping (20 s)
    assert np.max(np.abs(x)) < 0.03                 # x_t: small oscillation about 0
    assert not r["fallen"].any()


@pytest.mark.parametrize("case", [
    dict(name="fig2", x0=[0.0, 0.1, 0.0, 0.0]),
    # spins up to 24 rad/s through the saturation kink: RK4 needs a finer internal step there
    dict(name="saturated torque", x0=[0.05, -0.2, 0.1, 0.5], cmd=0.3, max_step=2.5e-5),
    dict(name="push force", x0=[0.0, 0.05, 0.0, 0.0], cmd=-0.05, push=2.0, push_model="force"),
    dict(name="push torque", x0=[0.0, 0.05, 0.0, 0.0], push=2.0, push_model="torque"),
], ids=lambda c: c["name"])
def test_trajectory_matches_solve_ivp(plant_fmu, v, case):
    h, n = 1e-3, 2000
    params = dict(x_t0=case["x0"][0], theta0=case["x0"][1], x_t_dot0=case["x0"][2],
                  theta_dot0=case["x0"][3], ground_contact=False,
                  push_model=1 if case.get("push_model") == "torque" else 0,
                  max_step=case.get("max_step", 1e-4))
    inst = Instance(plant_fmu, "plant")
    try:
        inst.init(**params, torque_cmd=case.get("cmd", 0.0), push_force=case.get("push", 0.0))
        r = inst.run(STATES + ["torque"], n, h)
    finally:
        inst.close()
    ref = reference(v, case["x0"], n * h, case.get("cmd", 0.0), case.get("push", 0.0),
                    case.get("push_model", "force"), t_eval=r["time"])
    for i, name in enumerate(STATES):
        assert np.max(np.abs(r[name] - ref.y[i])) < 1e-6, name
    np.testing.assert_allclose(r["torque"], np.clip(ref.y[4], -v.torque_max, v.torque_max),
                               atol=1e-9)
    if case.get("cmd", 0.0) > v.torque_max:
        assert r["torque"][-1] == pytest.approx(v.torque_max, abs=1e-15)  # saturated


def test_result_does_not_depend_on_the_communication_step(plant_fmu):
    """RK4 lands on every communication point: 1 step of 10 ms with max_step 1 ms is the same
    computation as 10 steps of 1 ms."""
    a = run_plant(plant_fmu, 10, 1e-3, theta0=0.2, max_step=1e-3)
    b = run_plant(plant_fmu, 1, 1e-2, theta0=0.2, max_step=1e-3)
    for name in STATES:
        assert a[name][-1] == pytest.approx(b[name][-1], rel=1e-13, abs=1e-15)


def test_kinematic_outputs(plant_fmu, v):
    r = run_plant(plant_fmu, 300, 1e-3, theta0=0.1, x_t_dot0=0.3, theta_dot0=-0.5)
    np.testing.assert_allclose(r["wheel_angle"], r["x_t"] / v.r_w, rtol=1e-14)
    np.testing.assert_allclose(r["wheel_speed"], r["x_t_dot"] / v.r_w, rtol=1e-14)
    np.testing.assert_allclose(r["wheel_speed_rpm"], r["wheel_speed"] * 60 / (2 * np.pi), rtol=1e-13)
    np.testing.assert_allclose(r["motor_angle"], v.gear_ratio * (r["x_t"] / v.r_w - r["theta"]),
                               rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(r["motor_speed"],
                               v.gear_ratio * (r["x_t_dot"] / v.r_w - r["theta_dot"]),
                               rtol=1e-13, atol=1e-13)
    np.testing.assert_array_equal(r["imu_omega"], r["theta_dot"])
    # the gearbox output turns with the chassis: its speed is the wheel's relative to it
    np.testing.assert_allclose(r["gearbox_speed_rpm"],
                               (r["x_t_dot"] / v.r_w - r["theta_dot"]) * 60 / (2 * np.pi),
                               rtol=1e-13, atol=1e-12)


def test_imu_specific_force_is_the_second_derivative_of_the_imu_position(plant_fmu, v):
    """Independent check: differentiate the IMU position twice numerically."""
    h = 1e-4
    r = run_plant(plant_fmu, 3000, h, theta0=0.3, theta_dot0=-1.0, torque_cmd=0.05)
    th, d = r["theta"], v.imu_distance
    px = r["x_t"] + d * np.sin(th)
    pz = v.r_w + d * np.cos(th)
    ax = (px[2:] - 2 * px[1:-1] + px[:-2]) / h ** 2
    az = (pz[2:] - 2 * pz[1:-1] + pz[:-2]) / h ** 2 + v.g
    c, s = np.cos(th[1:-1]), np.sin(th[1:-1])
    np.testing.assert_allclose(r["imu_ax"][1:-1], ax * c - az * s, atol=2e-3)
    np.testing.assert_allclose(r["imu_az"][1:-1], ax * s + az * c, atol=2e-3)


def test_ground_contact_stops_the_fall_and_latches_fallen(plant_fmu, v):
    r = run_plant(plant_fmu, 1500, 1e-3, theta0=0.1)
    assert r["fallen"][-1] and not r["fallen"][0]
    k = np.argmax(r["fallen"])
    assert np.all(r["fallen"][k:])
    assert np.all(np.abs(r["theta"]) <= v.ground_angle + 1e-12)
    assert r["theta"][-1] == pytest.approx(v.ground_angle)
    assert r["theta_dot"][-1] == 0.0
    # lying at rest: the accelerometer sees gravity only, theta = atan2(-ax, az)
    assert r["imu_ax"][-1] == pytest.approx(-v.g * np.sin(v.ground_angle), abs=1e-3)
    assert r["imu_az"][-1] == pytest.approx(v.g * np.cos(v.ground_angle), abs=1e-3)


def test_imu_at_rest_reads_gravity(plant_fmu, v):
    """Upright and still: the chassis is an equilibrium; a_x = -g sin 0, a_z = g."""
    r = run_plant(plant_fmu, 5, 1e-3)
    assert r["imu_ax"][-1] == 0.0
    assert r["imu_az"][-1] == pytest.approx(v.g, rel=1e-15)


def test_variable_communication_steps_land_on_the_reference(plant_fmu, v):
    """canHandleVariableCommunicationStepSize: uneven steps, same trajectory."""
    steps = np.random.default_rng(1).uniform(1e-4, 7e-3, 300)
    inst = Instance(plant_fmu, "plant")
    try:
        inst.init(theta0=0.1, ground_contact=False)
        t, got = [0.0], [[inst.get(n) for n in STATES]]
        for h in steps:
            inst.step(float(h))
            t.append(inst.time)
            got.append([inst.get(n) for n in STATES])
    finally:
        inst.close()
    ref = reference(v, [0.0, 0.1, 0.0, 0.0], t[-1], t_eval=np.array(t))
    assert np.max(np.abs(np.array(got) - ref.y[:4].T)) < 1e-6
