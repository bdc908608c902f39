"""The project's closed loop (Plant, Sensors, Controller, Scenario FMUs) under the master.

Independent truth for the full-state LQR loop: a monolithic sampled-data simulation written
here with scipy. The plant equations (eq 14 with both wheels and wheel-ground damping) are
written again below with ``math`` (and checked against ``verifier.model.nonlinear.f``); the
5 ms torque modulator and the torque saturation are included exactly as the paper's actuator
(dT_m/dt = (T* - T_m)/tau_m, T_w = clamp(T_m, +-T_max)); the command T* = -K (x_k - x_ref,k) is
held (ZOH) over each 1 ms and integrated with DOP853 at rtol 1e-12. The scenario makes the
saturation active at the start (0.2 rad initial tilt).

Latency of each scheme (checked below against references with 0 and 1 step of delay):
Gauss-Seidel with the derived order (plant, scenario, sensors, controller) gives no added
latency: the torque over [t_k, t_k+1) uses x(t_k). Jacobi adds one step per FMU boundary that
is not cut by the order; in this two-component loop plant -> controller -> plant that is one
step: the torque over [t_k, t_k+1) uses x(t_k-1).
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from test_master_toyfmu import fault_fmu, project_fmus, project_ssp
from verifier.design import design_controller
from verifier.log import read_log
from verifier.master import simulate
from verifier.model.nonlinear import f as model_f
from verifier.scenario import scenario_from_text
from verifier.vehicle import load_vehicle

LQR = """
scenario:
  duration: 10 s
  step: 1 ms
  initial_state: {theta: 0.2 rad}
  setpoint: {kind: step, time: 2 s, final: 30 cm}
  parameters:
    controller.full_state: true
    sensors.noise: false
"""


def _rhs_factory(v):
    n = v.n_motors
    m_eq = v.m_b + n * (v.m_w + v.I_w / v.r_w ** 2)
    I_eq = v.I_b + v.m_b * v.l ** 2

    def rhs(t, z, cmd):
        x, th, xd, thd, tm = z
        T = min(max(tm, -v.torque_max), v.torque_max)
        s, c = math.sin(th), math.cos(th)
        e12 = v.m_b * v.l * c
        q1 = T / v.r_w + v.m_b * v.l * thd * thd * s - n * v.b_w / v.r_w ** 2 * xd
        q2 = -T + v.m_b * v.g * v.l * s
        det = m_eq * I_eq - e12 * e12
        return [xd, thd, (I_eq * q1 - e12 * q2) / det, (m_eq * q2 - e12 * q1) / det,
                (cmd - tm) / v.tau_m]
    return rhs


def reference(delay: int, duration=10.0, h=1e-3, theta0=0.2, step_time=2.0, final=0.3,
              vehicle=None):
    """Monolithic sampled-data run: states at t_k, k = 0..N, command with ``delay`` steps."""
    v = vehicle or load_vehicle()
    K = np.asarray(design_controller(v).K, dtype=float)
    rhs = _rhs_factory(v)
    n = round(duration / h)
    z = np.array([0.0, theta0, 0.0, 0.0, 0.0])
    xs = np.empty((n + 1, 5))
    xs[0] = z
    for k in range(n):
        j = max(k - delay, 0)
        x_ref = final if j * h >= step_time else 0.0
        cmd = -float(K @ (xs[j, :4] - np.array([x_ref, 0.0, 0.0, 0.0])))
        sol = solve_ivp(rhs, (k * h, (k + 1) * h), z, method="DOP853", rtol=1e-12,
                        atol=1e-14, args=(cmd,))
        z = sol.y[:, -1]
        xs[k + 1] = z
    return xs


@pytest.fixture(scope="module")
def refs():
    return {0: reference(0), 1: reference(1)}


@pytest.fixture(scope="module")
def ssp():
    return project_ssp()


def test_reference_equations_are_the_models():
    v = load_vehicle()
    rhs = _rhs_factory(v)
    for x in ([0.1, 0.2, -0.3, 0.4], [0.0, -0.5, 1.0, -2.0]):
        z = [*x, 0.05]
        np.testing.assert_allclose(rhs(0.0, z, 0.0)[:4], model_f(x, 0.05, v), rtol=1e-12,
                                   atol=1e-14)


def test_gauss_seidel_matches_monolithic_sampled_data(ssp, refs):
    r = simulate(scenario_from_text(LQR), ssp=ssp, scheme="gauss-seidel")
    assert r.status == "completed", r.message
    assert r.order == ["plant", "scenario", "sensors", "controller"]
    ref = refs[0]
    assert np.max(np.abs(r["plant.torque"].values)) == pytest.approx(
        load_vehicle().torque_max)  # the saturation was active
    assert np.max(np.abs(r["plant.x_t"].values - ref[:, 0])) < 1e-6
    assert np.max(np.abs(r["plant.theta"].values - ref[:, 1])) < 1e-6
    # the latency is zero: a one-step-late command is far off
    assert np.max(np.abs(r["plant.theta"].values - refs[1][:, 1])) > 1e-4


def test_jacobi_adds_one_step_of_latency(ssp, refs):
    r = simulate(scenario_from_text(LQR), ssp=ssp, scheme="jacobi")
    assert r.status == "completed", r.message
    assert np.max(np.abs(r["plant.x_t"].values - refs[1][:, 0])) < 1e-6
    assert np.max(np.abs(r["plant.theta"].values - refs[1][:, 1])) < 1e-6
    assert np.max(np.abs(r["plant.theta"].values - refs[0][:, 1])) > 1e-4


def test_vehicle_override_applies_without_rebuilding(ssp, tmp_path):
    # a heavier chassis and its own LQR design, set as parameters on the same FMUs
    from importlib import resources
    text = (resources.files("verifier").joinpath("data", "vehicle.yaml").read_text("utf-8")
            .replace("mass: 0.5 kg", "mass: 0.8 kg").replace("com_distance: 0.06 m",
                                                             "com_distance: 0.08 m"))
    heavy_file = tmp_path / "heavy.yaml"
    heavy_file.write_text(text)
    heavy = load_vehicle(heavy_file)
    assert heavy.m_b == 0.8 and heavy.l == 0.08
    scen = scenario_from_text(LQR.replace("duration: 10 s", "duration: 3 s"))
    r = simulate(scen, ssp=ssp, vehicle=heavy_file)
    assert r.parameters["plant.m_b"] == 0.8
    ref = reference(0, duration=3.0, vehicle=heavy)
    assert np.max(np.abs(r["plant.theta"].values - ref[:, 1])) < 1e-6
    assert np.max(np.abs(r["plant.x_t"].values - ref[:, 0])) < 1e-6
    nominal = simulate(scen, ssp=ssp)
    assert np.max(np.abs(nominal["plant.theta"].values - ref[:, 1])) > 1e-3


CHAIN = """
scenario:
  duration: 2 s
  initial_state: {theta: 3 deg}
  setpoint: {kind: sine, amplitude: 0.2 m, period: 4 s}
  parameters:
    sensors.noise: false
    sensors.gyro_bias: 0 rad/s
"""


@pytest.mark.parametrize("scheme, latency", [("gauss-seidel", 0), ("jacobi", 2)])
def test_measurement_latency_is_one_step_per_boundary(ssp, scheme, latency):
    """plant -> sensors -> controller: Jacobi adds one step at each of the two boundaries, so
    the controller's gyro measurement at t_k is the plant's rate at t_k-2; the derived
    Gauss-Seidel order adds none. (The gyro reading is the rate rounded to one LSB.)"""
    r = simulate(scenario_from_text(CHAIN), ssp=ssp, scheme=scheme)
    assert r.status == "completed"
    lsb = 1.0 / load_vehicle().gyro_sensitivity
    rate = r["plant.theta_dot"].values
    measured = r["controller.y_theta_dot"].values
    k = np.arange(5, len(rate))

    def worst(d):
        return np.max(np.abs(measured[k] - rate[k - d]))
    assert worst(latency) <= 0.5 * lsb + 1e-12
    for other in {0, 1, 2, 3} - {latency}:
        assert worst(other) > 2 * lsb


def test_falling_over_is_an_event_not_a_crash(ssp, tmp_path):
    scen = tmp_path / "fall.yaml"
    scen.write_text("scenario:\n  duration: 5 s\n  initial_state: {theta: 60 deg}\n")
    log = tmp_path / "fall.mcap"
    cp = subprocess.run([sys.executable, "-m", "verifier.cli", "simulate", str(scen), "--ssp",
                         str(ssp), "--log", str(log)], capture_output=True, text=True)
    assert cp.returncode == 0, cp.stderr
    assert cp.stdout.startswith("fallen:")
    data = read_log(log)
    assert data.status == "fallen"
    [event] = data.events
    assert event.kind == "fallen" and event.component == "plant"
    t_end = data["plant.theta"].t[-1]
    assert event.time == t_end < 5.0
    theta = data["plant.theta"].values
    assert abs(theta[-1]) == pytest.approx(load_vehicle().ground_angle)
    assert np.all(np.abs(theta[:-1]) < load_vehicle().ground_angle)
    assert bool(data["plant.fallen"].values[-1]) and not data["plant.fallen"].values[:-1].any()


PAPER_SINE = """
scenario:
  duration: 30 s
  step: 1 ms
  scheme: gauss-seidel
  seed: 7
  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}
"""


def _wallclock_span(data: bytes) -> tuple[int, int]:
    """Byte range of the wallclock metadata record (opcode 0x0C) in the data section."""
    key = b"wallclock"
    i = data.index(key)
    start = i - 4 - 1 - 8          # name length (u32), record length (u64), opcode
    assert data[start] == 0x0C
    length = int.from_bytes(data[start + 1:start + 9], "little")
    return start, start + 9 + length


def test_paper_sine_lqg_end_to_end_and_reproducible(ssp, tmp_path):
    from mcap.reader import make_reader

    scen = scenario_from_text(PAPER_SINE)
    logs = [tmp_path / "a.mcap", tmp_path / "b.mcap"]
    results = [simulate(scen, ssp=ssp, log=p) for p in logs]
    r = results[0]
    assert r.status == "completed", r.message
    assert len(r["plant.x_t"]) == 30001
    # the estimate is fed by the noisy sensors and follows the true state
    assert np.max(np.abs(r["controller.xhat_theta"].values - r["plant.theta"].values)) < 0.05
    with open(logs[0], "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        topics = {c.topic for c in summary.channels.values()}
        assert topics == {"/plant", "/sensors", "/controller", "/scenario"}
        assert summary.statistics.message_count == 4 * 30001
        assert len(summary.chunk_indexes) > 10  # streamed in chunks, not one blob
        names = {m.name for m in reader.iter_metadata()}
    assert {"run", "scenario", "sha256", "versions", "end", "wallclock"} <= names
    data = read_log(logs[0])
    assert data.metadata["scenario"]["text"] == PAPER_SINE
    assert data.metadata["end"]["status"] == "completed"
    np.testing.assert_array_equal(data["sensors.gyro_raw"].values, r["sensors.gyro_raw"].values)
    a, b = logs[0].read_bytes(), logs[1].read_bytes()
    assert len(a) == len(b)
    sa, sb = _wallclock_span(a), _wallclock_span(b)
    assert sa == sb
    assert a[:sa[0]] == b[:sb[0]] and a[sa[1]:] == b[sb[1]:]
    # the seed matters: another seed gives other sensor samples
    other = simulate(scen, ssp=ssp, duration=0.1, parameters={"sensors.seed": 8})
    assert not np.array_equal(other["sensors.gyro_raw"].values, r["sensors.gyro_raw"]
                              .values[:101])


@pytest.fixture(scope="module")
def fault_ssp(tmp_path_factory):
    """The closed loop plus a component fed by plant.theta that fails at t = 3 s."""
    from verifier.system.closed_loop import CONNECTIONS, structure_from_fmus
    from verifier.system.ssp_write import write_ssp

    out = tmp_path_factory.mktemp("fault")
    fmus = {name.lower(): path for name, path in project_fmus().items()}
    fmus["fault"] = fault_fmu(out)
    system = structure_from_fmus("FaultyLoop", fmus,
                                 CONNECTIONS + (("plant", "theta", "fault", "u"),))
    return write_ssp(system, out / "FaultyLoop.ssp")


def test_fault_at_3s_leaves_a_valid_log_and_a_one_line_error(fault_ssp, tmp_path):
    scen = tmp_path / "fault.yaml"
    scen.write_text("scenario:\n  duration: 5 s\n  setpoint: {kind: step, time: 1 s, "
                    "final: 10 cm}\n")
    log = tmp_path / "fault.mcap"
    cp = subprocess.run([sys.executable, "-m", "verifier.cli", "simulate", str(scen), "--ssp",
                         str(fault_ssp), "--log", str(log)], capture_output=True, text=True)
    assert cp.returncode == 1
    assert cp.stderr.count("\n") == 1 and cp.stdout == ""
    assert "fault: fmi2DoStep at t = 3 s returned fmi2Error" in cp.stderr
    assert "injected fault" in cp.stderr
    data = read_log(log)
    assert data.status == "error" and not data.truncated
    for comp in ("plant", "sensors", "controller", "scenario", "fault"):
        t = data[f"{comp}.{'u' if comp == 'fault' else next(iter(_outputs(data, comp)))}"].t
        assert t[0] == 0.0 and t[-1] == pytest.approx(3.0) and len(t) == 3001
    errors = [e for e in data.events if e.kind == "error"]
    assert len(errors) == 1 and errors[0].time == pytest.approx(3.0)
    assert errors[0].component == "fault"
    assert data.metadata["end"]["failed_components"] == "fault"


def _outputs(data, comp):
    return [k.split(".", 1)[1] for k in data.signals if k.startswith(comp + ".")]
