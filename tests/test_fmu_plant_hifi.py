"""PlantHiFi against independent truth: the existing Plant (and its scipy reference) in the
reduced configuration, the Lagrangian's energy, and one analytic case per switched-on effect
(slip onset at the friction limit, motor stall torque, no-load speed, current limit, Coulomb
friction, backlash dead band, motor spread)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_fmu_plant import STATES, reference
from test_fmu_support import Instance, built_fmus

from verifier.vehicle import load_vehicle

#: every effect off: identical wheels, rolling without slip, ideal torque modulator, rigid
#: frictionless gearbox without rotor inertia
REDUCED = dict(slip=False, dc_motor=False, rotor_inertia=0.0, gear_coulomb=0.0, backlash=0.0,
               motor1_scale=1.0, motor2_scale=1.0)
COMPARED = STATES + ["motor_angle", "motor_speed", "imu_ax", "imu_az", "imu_omega", "torque",
                     "wheel_angle", "wheel_speed", "gearbox_speed_rpm"]


@pytest.fixture(scope="module")
def fmus():
    return built_fmus()[0]


@pytest.fixture(scope="module")
def v():
    return load_vehicle()


def _run(path, names, n, h, inputs=None, **params):
    inst = Instance(path, "hifi")
    try:
        inst.init(**params)
        return inst.run(names, n, h, inputs)
    finally:
        inst.close()


def _rel(a, b):
    return np.max(np.abs(a - b)) / max(np.max(np.abs(a)), 1e-300)


# -- reduction --------------------------------------------------------------------------------
@pytest.mark.parametrize("case", [
    dict(name="fall", x0=[0.0, 0.1, 0.0, 0.0]),
    dict(name="saturated torque", x0=[0.05, -0.2, 0.1, 0.5], cmd=0.3, max_step=2.5e-5),
    dict(name="push force", x0=[0.0, 0.05, 0.0, 0.0], cmd=-0.05, push=2.0, push_model=0),
    dict(name="push torque", x0=[0.0, 0.05, 0.0, 0.0], push=2.0, push_model=1),
], ids=lambda c: c["name"])
def test_reduced_hifi_reproduces_plant_and_the_scipy_reference(fmus, v, case):
    h, n = 1e-3, 2000
    params = dict(x_t0=case["x0"][0], theta0=case["x0"][1], x_t_dot0=case["x0"][2],
                  theta_dot0=case["x0"][3], ground_contact=False,
                  push_model=case.get("push_model", 0), max_step=case.get("max_step", 1e-4),
                  torque_cmd=case.get("cmd", 0.0), push_force=case.get("push", 0.0))
    plant = _run(fmus["Plant"], COMPARED, n, h, **params)
    hifi = _run(fmus["PlantHiFi"], COMPARED, n, h, **params, **REDUCED)
    for name in COMPARED:
        assert _rel(plant[name], hifi[name]) < 1e-6, name
    ref = reference(v, case["x0"], n * h, case.get("cmd", 0.0), case.get("push", 0.0),
                    "torque" if case.get("push_model") == 1 else "force", t_eval=hifi["time"])
    for i, name in enumerate(STATES):
        assert np.max(np.abs(hifi[name] - ref.y[i])) < 1e-6, name


SHIPPED = ["requirements/sine_tracking.yaml", "requirements/initial_angle.yaml",
           "requirements/push_recovery.yaml"]
LOOP_SIGNALS = ["plant.x_t", "plant.theta", "plant.x_t_dot", "plant.theta_dot", "plant.torque",
                "plant.motor_angle", "plant.imu_ax", "plant.imu_az", "plant.gearbox_speed_rpm",
                "controller.torque_cmd"]


@pytest.mark.parametrize("path", SHIPPED)
def test_reduced_hifi_reproduces_plant_in_the_closed_loop_of_the_shipped_scenarios(path):
    """The shipped scenarios (first 10 s) on BalancingRobot.ssp and on BalancingRobotHiFi.ssp
    with every effect off, with the full-state LQR of section V (controller.full_state):
    inside the LQG loop the sensors' quantisation turns rounding differences of 1e-16 into
    count flips, which the replay test below covers instead."""
    from verifier.master.run import default_ssp, simulate
    from verifier.requirements.loader import load_requirement_file
    from verifier.requirements.runs import system_ssp

    rf = load_requirement_file(path)
    loop = {"controller.full_state": True}
    a = simulate(rf.scenario, ssp=default_ssp(), parameters=loop, duration=10.0)
    b = simulate(rf.scenario, ssp=system_ssp("hifi"), duration=10.0,
                 parameters=dict(loop, **{f"plant.{k}": (f"{val} kg*m^2" if k == "rotor_inertia"
                                                         else f"{val} N*m" if k == "gear_coulomb"
                                                         else f"{val} rad" if k == "backlash"
                                                         else val)
                                          for k, val in REDUCED.items()}))
    assert a.status == b.status == "completed"
    for name in LOOP_SIGNALS:
        assert _rel(a.signals[name].values, b.signals[name].values) < 1e-6, name


@pytest.mark.parametrize("path", SHIPPED)
def test_reduced_hifi_reproduces_plant_on_the_lqg_inputs_of_the_shipped_scenarios(fmus, path):
    """Replay of the LQG loop's plant inputs (torque command and push of each shipped scenario
    on Plant) into both plants, open loop: 2 s, since the open-loop pole at +8.2 1/s grows
    any difference by e^(8.2 t)."""
    from verifier.master.run import simulate
    from verifier.requirements.loader import load_requirement_file
    from verifier.scenario import scenario_parameters

    rf = load_requirement_file(path)
    scenario = rf.scenario
    if scenario.push is not None:     # the push inside the replayed window
        from dataclasses import replace
        scenario = replace(scenario, push=replace(scenario.push, time=0.5))
    run = simulate(scenario, duration=2.0)
    u = run.signals["plant.torque_cmd"].values
    f = run.signals["plant.push_force"].values
    init = {k.split(".", 1)[1]: val for k, val in scenario_parameters(scenario).items()
            if k.startswith("plant.")}

    def inputs(k, t):
        return {"torque_cmd": u[k], "push_force": f[k]}

    n, h = len(u) - 1, scenario.step
    plant = _run(fmus["Plant"], COMPARED, n, h, inputs, **init)
    hifi = _run(fmus["PlantHiFi"], COMPARED, n, h, inputs, **init, **REDUCED)
    # the replay is the closed loop's run
    assert _rel(run.signals["plant.x_t"].values, plant["x_t"]) < 1e-12
    assert np.max(np.abs(plant["theta"])) > 1e-3
    for name in COMPARED:
        assert _rel(plant[name], hifi[name]) < 1e-6, name


def test_identical_wheels_drive_straight(fmus):
    r = _run(fmus["PlantHiFi"], ["yaw_rate", "pos_y", "heading", "x_t", "pos_x"], 500, 1e-3,
             theta0=0.1, torque_cmd=0.02, ground_contact=False, **REDUCED)
    assert np.all(r["yaw_rate"] == 0.0) and np.all(r["pos_y"] == 0.0)
    np.testing.assert_array_equal(r["pos_x"], r["x_t"])


# -- the 3-D terms: energy of the Lagrangian ---------------------------------------------------
def test_energy_is_conserved_while_pitching_and_turning(fmus, v):
    """No dissipation and no drive: T + V of the Lagrangian (written here from the energies,
    not from the equations of motion) stays constant while the chassis falls through and the
    vehicle spins; a wrong centripetal or Coriolis term breaks it."""
    hf = v.hifi
    params = dict(REDUCED, b_w=0.0, rotor_inertia=hf.rotor_inertia, ground_contact=False,
                  theta0=0.3, yaw_rate0=3.0, x_t_dot0=0.2, theta_dot0=-0.5, max_step=2.5e-5)
    r = _run(fmus["PlantHiFi"], ["x_t_dot", "yaw_rate", "theta", "theta_dot", "wheel_speed_1",
                                 "wheel_speed_2"], 1500, 1e-3, **params)
    th, thd, w, vel = r["theta"], r["theta_dot"], r["yaw_rate"], r["x_t_dot"]
    s, c = np.sin(th), np.cos(th)
    b = hf.track_width / 2
    jr = hf.rotor_inertia * v.gear_ratio ** 2
    vcom2 = (vel + v.l * c * thd) ** 2 + (v.l * s * w) ** 2 + (v.l * s * thd) ** 2
    kin = (0.5 * v.m_b * vcom2 + 0.5 * v.I_b * thd ** 2
           + 0.5 * (hf.I_roll * s ** 2 + hf.I_yaw * c ** 2) * w ** 2
           + 0.5 * v.m_w * ((vel + b * w) ** 2 + (vel - b * w) ** 2) + hf.I_wd * w ** 2
           + 0.5 * v.I_w * (r["wheel_speed_1"] ** 2 + r["wheel_speed_2"] ** 2)
           + 0.5 * jr * ((r["wheel_speed_1"] - thd) ** 2 + (r["wheel_speed_2"] - thd) ** 2))
    energy = kin + v.m_b * v.g * v.l * c
    assert np.max(np.abs(th)) > 2.0 and np.max(np.abs(w)) > 1.0   # it did fall and turn
    assert np.ptp(energy) < 1e-8 * np.max(np.abs(kin))
    # the wheels roll: each wheel's speed is its contact point's over r
    np.testing.assert_allclose(r["wheel_speed_1"], (vel + b * w) / v.r_w, rtol=1e-12)


# -- slip ---------------------------------------------------------------------------------------
def _friction_peak(hf):
    s = np.linspace(1e-6, 1.0, 200001)
    mu = (hf.mu_dynamic + (hf.mu_static - hf.mu_dynamic) * np.exp(-(s / hf.v_stribeck) ** 2))
    return np.max(mu * np.tanh(s / hf.v_reg))


def test_slip_starts_at_the_friction_limit(fmus, v):
    """At rest, a torque step T: rolling needs the traction F = (T/2 - I_w a/r)/r per wheel
    with a = T (I_eq/r + m_b l) / (m_eq I_eq - (m_b l)^2) (eq 14 at theta = 0), against the
    normal force (m_b + 2 m_w) g / 2. The centre of mass sits on the axle (l -> 0), so the
    chassis' reaction turns it without changing the demand. Below the friction law's peak the
    wheels creep, above it they spin up."""
    hf = v.hifi
    v = v.with_values(l=1e-9)
    det = v.m_eq * v.I_eq - (v.m_b * v.l) ** 2
    accel_per_T = (v.I_eq / v.r_w + v.m_b * v.l) / det
    traction_per_T = (0.5 - v.I_w * accel_per_T / v.r_w) / v.r_w
    normal = (v.m_b + 2 * v.m_w) * v.g / 2
    t_star = _friction_peak(hf) * normal / traction_per_T
    base = dict(REDUCED, slip=True, tau_m=0.0, torque_max=10.0, ground_contact=False,
                max_step=2.5e-5, l=v.l, b_w=0.0)   # no damping: a constant demand
    names = ["slip_velocity_1", "slip_velocity_2", "normal_force_1", "traction_1"]
    low = _run(fmus["PlantHiFi"], names, 40, 1e-3, torque_cmd=0.95 * t_star, **base)
    high = _run(fmus["PlantHiFi"], names, 40, 1e-3, torque_cmd=1.05 * t_star, **base)
    assert low["normal_force_1"][0] == pytest.approx(normal, rel=1e-12)
    assert np.max(np.abs(low["slip_velocity_1"])) < 3 * hf.v_reg
    assert np.max(np.abs(high["slip_velocity_1"])) > 10 * hf.v_reg
    np.testing.assert_array_equal(high["slip_velocity_1"], high["slip_velocity_2"])
    # without slip the constraint force is the analytic traction
    roll = _run(fmus["PlantHiFi"], ["traction_1", "friction_use_1"], 1, 1e-3,
                torque_cmd=t_star, **dict(base, slip=False))
    assert roll["traction_1"][1] == pytest.approx(traction_per_T * t_star, rel=2e-3)


def test_slip_with_ample_friction_follows_the_rolling_model(fmus):
    common = dict(REDUCED, theta0=0.05, torque_cmd=0.01, ground_contact=False, max_step=2.5e-5)
    names = ["x_t", "theta", "x_t_dot"]
    roll = _run(fmus["PlantHiFi"], names, 300, 1e-3, **common)
    slip = _run(fmus["PlantHiFi"], names, 300, 1e-3, **dict(common, slip=True))
    # regularised law: a creep of v_reg * F / (mu N) only
    assert np.max(np.abs(roll["theta"] - slip["theta"])) < 2e-2 * np.max(np.abs(roll["theta"]))


# -- ground compliance --------------------------------------------------------------------------
@pytest.mark.parametrize("z0", [5e-5, 4e-4], ids=["in contact", "bouncing"])
def test_ground_compliance_sinks_by_the_weight_and_rings_at_the_damped_frequency(fmus, v, z0):
    """Upright and at rest, the vehicle (mass m = m_b + 2 m_w) on two contacts of stiffness k
    and damping c: m z'' = -2 k z - 2 c z' - m g. Static sinking m g / (2 k); released z0 above
    it, z - z_eq = z0 exp(-s t) (cos w_d t + s / w_d sin w_d t), s = c / m,
    w_d = sqrt(2 k / m - s^2), while both contacts push (z0 below the static sinking). From
    higher up the wheels leave the ground (N = 0) and the vehicle falls freely, z'' = -g."""
    hf = v.hifi
    k, c, m = hf.ground_stiffness, hf.ground_damping, v.m_b + 2 * v.m_w
    z_eq = -m * v.g / (2 * k)
    h, n = 1e-4, 3000
    r = _run(fmus["PlantHiFi"], ["axle_height", "axle_vertical_speed", "normal_force_1",
                                 "normal_force_2", "theta", "imu_az"], n, h,
             **dict(REDUCED, ground_compliance=True, ground_z0=z0, ground_contact=False,
                    max_step=2.5e-5))
    t, z = r["time"], r["axle_height"]
    assert np.all(r["theta"] == 0.0)
    if z0 < -z_eq:
        s = c / m
        wd = math.sqrt(2 * k / m - s * s)
        exact = z_eq + z0 * np.exp(-s * t) * (np.cos(wd * t) + s / wd * np.sin(wd * t))
        np.testing.assert_allclose(z, exact, rtol=0, atol=1e-6 * z0)
        # the weight on the two contacts, shared equally
        np.testing.assert_allclose(r["normal_force_1"][-1], m * v.g / 2, rtol=1e-3)
        assert r["normal_force_1"][-1] == r["normal_force_2"][-1]
        # the accelerometer feels the bounce: specific force g + z'' along the upright axis
        zdd = -(2 * k * (z - z_eq) + 2 * c * r["axle_vertical_speed"]) / m
        np.testing.assert_allclose(r["imu_az"], v.g + zdd, rtol=0, atol=1e-9 * v.g)
        assert np.abs(zdd).max() > 0.5 * (2 * k / m) * z0
    else:
        air = (r["normal_force_1"] == 0.0) & (z > 0)
        assert air.any()
        # ballistic while in the air: z'' = -g (second differences of the samples)
        i = np.nonzero(air[1:-1] & air[:-2] & air[2:])[0] + 1
        zdd = (z[i + 1] - 2 * z[i] + z[i - 1]) / h ** 2
        np.testing.assert_allclose(zdd, -v.g, rtol=1e-6)
    assert z[-1] == pytest.approx(z_eq, rel=2e-2)   # settled on the static sinking


def test_ground_compliance_off_leaves_the_ground_rigid(fmus):
    r = _run(fmus["PlantHiFi"], ["axle_height", "axle_vertical_speed"], 200, 1e-3,
             **dict(REDUCED, theta0=0.1, ground_z0=1e-3, ground_contact=False))
    assert np.all(r["axle_height"] == 0.0) and np.all(r["axle_vertical_speed"] == 0.0)


# -- DC motor, gearbox -------------------------------------------------------------------------
def _bench(fmus, rig, n, h=1e-3, **params):
    names = ["wheel_speed_1", "wheel_speed_2", "wheel_torque_1", "wheel_torque_2",
             "motor_current_1", "rotor_angle_1", "wheel_angle_1", "x_t", "theta"]
    base = dict(REDUCED, dc_motor=True, rig=rig, torque_cmd=1.0, ground_contact=False)
    base.update(params)
    return _run(fmus["PlantHiFi"], names, n, h, **base)


def test_stall_torque_is_the_papers_motor_torque(fmus, v):
    hf = v.hifi
    r = _bench(fmus, 2, 20)
    stall = v.gear_ratio * hf.k_e * hf.supply_voltage / hf.resistance
    assert r["motor_current_1"][-1] == pytest.approx(hf.supply_voltage / hf.resistance, rel=1e-9)
    assert r["wheel_torque_1"][-1] == pytest.approx(stall, rel=1e-9)
    # the vehicle file's motor constants reproduce the paper's 8.5e-3 kgf m at stall
    assert stall == pytest.approx(8.5e-3 * 9.80665, rel=1e-3)
    assert np.all(r["wheel_speed_1"] == 0.0) and np.all(r["x_t"] == 0.0)
    limited = _bench(fmus, 2, 20, current_limit=0.05)
    assert limited["wheel_torque_1"][-1] == pytest.approx(v.gear_ratio * hf.k_e * 0.05,
                                                          rel=1e-12)


def test_no_load_speed_is_110_rpm_and_falls_by_the_coulomb_friction(fmus, v):
    hf = v.hifi
    r = _bench(fmus, 1, 400, rotor_inertia=hf.rotor_inertia)
    w0 = hf.supply_voltage / (v.gear_ratio * hf.k_e)
    assert r["wheel_speed_1"][-1] == pytest.approx(w0, rel=1e-6)
    assert w0 * 60 / (2 * math.pi) == pytest.approx(110.0, rel=1e-3)     # section IV-D
    tc = hf.gear_coulomb
    fr = _bench(fmus, 1, 400, rotor_inertia=hf.rotor_inertia, gear_coulomb=tc)
    k = v.gear_ratio * hf.k_e
    expected = (k * hf.supply_voltage / hf.resistance - tc) / (k * k / hf.resistance)
    assert fr["wheel_speed_1"][-1] == pytest.approx(expected, rel=1e-6)
    assert fr["wheel_speed_1"][-1] < r["wheel_speed_1"][-1]


def test_backlash_dead_band_delays_the_wheel(fmus, v):
    """Ideal torque tau per motor on a free wheel: the rotor (J_r = G^2 J_m) crosses half the
    play alone, t_c = sqrt(backlash J_r / tau); until then the wheel does not move."""
    hf = v.hifi
    tau = 0.01   # per motor
    jr = hf.rotor_inertia * v.gear_ratio ** 2
    play = math.radians(2.0)
    t_c = math.sqrt(play * jr / tau)
    h = 1e-4
    r = _bench(fmus, 1, int(3 * t_c / h), h, dc_motor=False, tau_m=0.0, torque_cmd=2 * tau,
               rotor_inertia=hf.rotor_inertia, backlash=play, max_step=1e-5)
    t = r["time"]
    before, after = t < t_c - h, t > t_c + 2 * h
    assert np.all(r["wheel_speed_1"][before] == 0.0)
    assert np.all(r["wheel_torque_1"][before] == 0.0)
    np.testing.assert_allclose(r["rotor_angle_1"][before], 0.5 * tau / jr * t[before] ** 2,
                               rtol=1e-9, atol=1e-15)
    assert np.all(r["wheel_speed_1"][after] > 0.0)


def test_stronger_right_motor_turns_left(fmus):
    r = _run(fmus["PlantHiFi"], ["yaw_rate", "wheel_speed_1", "wheel_speed_2"], 200, 1e-3,
             **dict(REDUCED, motor1_scale=1.1, motor2_scale=0.9, torque_cmd=0.02,
                    ground_contact=False))
    assert r["yaw_rate"][-1] > 0.0 and r["wheel_speed_1"][-1] > r["wheel_speed_2"][-1]


def test_too_many_sub_steps_is_an_error_with_a_message(fmus):
    inst = Instance(fmus["PlantHiFi"], "hifi")
    try:
        inst.init(max_step=1e-9)
        assert inst.status_of("fmi2DoStep", 0.0, 1e-3, 1) >= 3
        assert any("sub-steps" in m for m in inst.errors())
    finally:
        inst.close()
