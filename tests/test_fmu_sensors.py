"""Sensors FMU: encoder eq 31, noise statistics, int16 quantisation, seeding, gyro mode eq 34."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal
from test_fmu_support import Instance, built_fmus, run_fresh


RAW = ["encoder_counts", "gyro_raw", "accel_x_raw", "accel_z_raw"]


@pytest.fixture(scope="module")
def sensors_fmu():
    return built_fmus()[0]["Sensors"]


def run_sensors(path, n, h=1e-3, inputs=None, **params):
    return run_fresh(path, "sensors", RAW, n, h, inputs, **params)


def eq31(phi, speed, delta, last):
    """Counts of eq 31: floor forward, ceil backward, hold when still."""
    if speed > 0:
        return math.floor(phi / delta)
    if speed < 0:
        return math.ceil(phi / delta)
    return last


def test_encoder_follows_eq31_on_a_ramp_up_and_down(sensors_fmu, v):
    h, delta = 1e-3, v.encoder_resolution

    def profile(t):  # motor angle [rad] and its rate: up at 7 rad/s, down at -9, then still
        if t < 0.4:
            return 0.05 + 7.0 * t, 7.0
        if t < 0.8:
            return 0.05 + 2.8 - 9.0 * (t - 0.4), -9.0
        return 0.05 + 2.8 - 3.6, 0.0

    def inputs(k, t):
        phi, rate = profile(t)
        return dict(motor_angle=phi, motor_speed=rate)

    phi0, _ = profile(0.0)
    r = run_sensors(sensors_fmu, 1000, h, inputs, noise=False, motor_angle=phi0)
    expected, last = [], round(phi0 / delta)  # first sample, still: nearest count
    expected.append(last)
    for k in range(1000):  # output after step k: the sample at t_k+1 on the inputs set at t_k
        phi, rate = profile(k * h)
        last = eq31(phi, rate, delta, last) if k > 0 or rate != 0 else last
        expected.append(last)
    np.testing.assert_array_equal(r["encoder_counts"], expected)
    counts = r["encoder_counts"]
    assert counts.max() > 20 and counts[-1] < counts.max()  # went up, came down, held
    # the reading lags the true angle by less than one count in the direction of motion
    true = np.array([profile(t)[0] for t in r["time"][:-1]])
    err = true - counts[1:] * delta
    up = r["time"][:-1] < 0.4
    assert np.all((err[up] >= 0) & (err[up] < delta))
    down = (r["time"][:-1] > 0.4) & (r["time"][:-1] < 0.8)
    assert np.all((err[down] <= 0) & (err[down] > -delta))


@pytest.fixture(scope="module")
def noise_samples(sensors_fmu, v):
    """1e5 samples of all three noisy channels at 1 kHz with zero inputs."""
    inst = Instance(sensors_fmu, "noise")
    try:
        inst.init(seed=7)
        vrs = [inst.vr(n) for n in ("gyro_raw", "accel_x_raw", "accel_z_raw")]
        out = np.empty((100_000, 3))
        for k in range(100_000):
            inst.step(1e-3)
            out[k] = inst.slave.getInteger(vrs)
    finally:
        inst.close()
    return out


@pytest.mark.parametrize("channel", [0, 1, 2], ids=["gyro", "accel_x", "accel_z"])
def test_noise_variance_matches_the_spectral_density(noise_samples, v, channel):
    """variance = density^2 * fs / 2 (one-sided density over the Nyquist band), fs = 1 kHz."""
    fs = 1000.0
    density, sens = ((v.gyro_noise_density, v.gyro_sensitivity) if channel == 0
                     else (v.accel_noise_density, v.accel_sensitivity))
    expected = density ** 2 * fs / 2
    x = noise_samples[:, channel] / sens
    assert x.var() == pytest.approx(expected, rel=0.05)
    assert abs(x.mean()) < 4 * math.sqrt(expected / len(x))
    # white: neighbouring samples are uncorrelated
    rho = np.corrcoef(x[:-1], x[1:])[0, 1]
    assert abs(rho) < 0.02


def test_same_seed_same_samples_other_seed_other_samples(sensors_fmu):
    a = run_sensors(sensors_fmu, 300, seed=11)
    b = run_sensors(sensors_fmu, 300, seed=11)
    c = run_sensors(sensors_fmu, 300, seed=12)
    for name in RAW[1:]:
        np.testing.assert_array_equal(a[name], b[name])
        assert np.any(a[name] != c[name])


def test_noise_does_not_depend_on_the_communication_step(sensors_fmu):
    """Samples are taken at t0 + k Ts whatever the step: 0.5 ms steps read the same values at
    the sample instants as 1 ms steps."""
    a = run_sensors(sensors_fmu, 100, 1e-3, seed=3)
    b = run_sensors(sensors_fmu, 200, 0.5e-3, seed=3)
    for name in RAW[1:]:
        np.testing.assert_array_equal(a[name], b[name][::2])


@pytest.mark.parametrize("value, expected", [
    (10.0, 32750), (-10.0, -32750),       # +-250 deg/s full scale = 32750 LSB
    (1.6, 2), (1.4, 1), (-1.6, -2), (0.51, 1), (0.49, 0), (-0.51, -1),  # round to nearest LSB
])
def test_gyro_int16_rounding_and_full_scale_saturation(sensors_fmu, v, value, expected):
    rate = value if abs(value) > 5 else value / v.gyro_sensitivity
    r = run_sensors(sensors_fmu, 2, noise=False, imu_omega=rate)
    assert r["gyro_raw"][-1] == expected


@pytest.mark.parametrize("value, expected", [(30.0, 32767), (-30.0, -32768)])
def test_accelerometer_saturates_at_the_int16_range(sensors_fmu, value, expected):
    """+-2 g at 16384 LSB/g is 32768 LSB: the int16 range clips first."""
    r = run_sensors(sensors_fmu, 2, noise=False, imu_ax=value, imu_az=value)
    assert r["accel_x_raw"][-1] == expected and r["accel_z_raw"][-1] == expected


def test_accelerometer_reads_one_g_and_bias(sensors_fmu, v):
    r = run_sensors(sensors_fmu, 2, noise=False, imu_az=v.g, accel_bias_x=0.1)
    assert r["accel_z_raw"][-1] == round(v.g * v.accel_sensitivity)
    assert r["accel_x_raw"][-1] == round(0.1 * v.accel_sensitivity)


def test_gyro_mode_matches_the_second_order_step_response(sensors_fmu, v):
    """eq 34 with a slow mode (20 Hz) so it is visible: exact integration between samples
    equals the analytic step response at the sample instants, whatever the step size. The
    step is applied after initialization (sample 0 reads 0); the output at t_k = k ms is
    the sample at t_k."""
    wn, zeta = 2 * np.pi * 20.0, 1 / np.sqrt(2)
    params = dict(noise=False, gyro_dynamics=True, gyro_natural_frequency=20.0,
                  gyro_damping=zeta, gyro_full_scale=100.0)
    step = lambda k, t: dict(imu_omega=2.0)  # step from 0 (initialisation) to 2 rad/s
    for h in (1e-3, 0.25e-3):
        r = run_sensors(sensors_fmu, int(0.1 / h), h, step, **params)
        t = np.arange(101) * 1e-3     # scipy starts the response at t[0]
        _, y = signal.step(([wn ** 2], [1, 2 * zeta * wn, wn ** 2]), T=t)
        expected = np.round(2.0 * y[1:] * v.gyro_sensitivity)
        m = int(round(1e-3 / h))
        assert r["gyro_raw"][0] == 0 and r["time"][m] == pytest.approx(1e-3)
        raw = r["gyro_raw"][m::m][:100]
        assert np.max(np.abs(raw - expected)) <= 1
    # with the paper's 27 kHz mode the dynamics are invisible at 1 kHz (section IV-B)
    fast = run_sensors(sensors_fmu, 10, 1e-3, step, noise=False, gyro_dynamics=True)
    ideal = run_sensors(sensors_fmu, 10, 1e-3, step, noise=False)
    np.testing.assert_array_equal(fast["gyro_raw"][2:], ideal["gyro_raw"][2:])
