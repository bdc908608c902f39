"""The closed loop's sensor readings are those of a reference sensor model written here,
sample by sample from sample 0.

The reference (plain Python from the published algorithms and the vehicle's sensor constants,
not from the FMU's code): xoshiro256** seeded through splitmix64 (Blackman and Vigna), normal
deviates by the Marsaglia polar method drawn gyro, accel x, accel z per sample, white noise of
variance density^2 fs / 2, int16 registers rounded to nearest and saturated, the encoder of
eq 31. It is driven by the sensors' logged inputs.

Under Gauss-Seidel (plant, scenario, sensors, controller) sample k reads the plant at t_k
with the k-th noise draws, sample 0 included: it is taken in initialization mode and
committed. (It used to be a preview that the first step took again from the plant at t_1:
the reading at t_1 repeated the noise of the reading at t_0 and every later reading used the
previous instant's draws.) Under Jacobi sample k >= 1 reads the plant held from t_k-1 (the
scheme's one-step delay), still with the k-th draws."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_master_toyfmu import project_ssp

from verifier.master import simulate
from verifier.scenario import scenario_from_text
from verifier.vehicle import load_vehicle

MASK = (1 << 64) - 1
SEED = 7
SCENARIO = """
scenario:
  duration: 0.2 s
  initial_state: {theta: 20 deg}
  setpoint: {kind: sine, amplitude: 0.2 m, period: 1 s}
"""


class Noise:
    """xoshiro256** seeded by splitmix64; Gaussian deviates by the polar method."""

    def __init__(self, seed: int):
        x = seed & MASK
        self.s = []
        for _ in range(4):
            x = (x + 0x9E3779B97F4A7C15) & MASK
            z = x
            z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
            z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
            self.s.append(z ^ (z >> 31))
        self.spare = None

    @staticmethod
    def _rotl(x, k):
        return ((x << k) | (x >> (64 - k))) & MASK

    def _next(self):
        s = self.s
        result = (self._rotl((s[1] * 5) & MASK, 7) * 9) & MASK
        t = (s[1] << 17) & MASK
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = self._rotl(s[3], 45)
        return result

    def normal(self):
        if self.spare is not None:
            out, self.spare = self.spare, None
            return out
        while True:
            u = 2.0 * ((self._next() >> 11) * 2.0 ** -53) - 1.0
            w = 2.0 * ((self._next() >> 11) * 2.0 ** -53) - 1.0
            r2 = u * u + w * w
            if 0.0 < r2 < 1.0:
                break
        f = math.sqrt(-2.0 * math.log(r2) / r2)
        self.spare = w * f
        return u * f


def register(value, sensitivity, full_scale):
    """int16 reading: nearest LSB (half away from zero), saturated at full scale and int16."""
    fs = math.floor(full_scale * sensitivity + 0.5)
    lsb = min(max(value * sensitivity, max(-fs, -32768.0)), min(fs, 32767.0))
    return int(math.copysign(math.floor(abs(lsb) + 0.5), lsb))


def reference_readings(inputs, v, lag: int):
    """Readings of samples k = 0..n-1; sample k >= 1 reads input row k - lag."""
    noise = Noise(SEED)
    band = 0.5 * (1.0 / (1.0 / v.accel_sample_rate))
    sg, sa = v.gyro_noise_density * math.sqrt(band), v.accel_noise_density * math.sqrt(band)
    count = None
    out = {n: [] for n in ("encoder_counts", "gyro_raw", "accel_x_raw", "accel_z_raw")}
    for k in range(len(inputs["imu_omega"])):
        row = 0 if k == 0 else k - lag
        x = {n: inputs[n][row] for n in inputs}
        rate = x["imu_omega"] + v.gyro_bias + sg * noise.normal()
        ax = x["imu_ax"] + v.accel_bias + sa * noise.normal()
        az = x["imu_az"] + v.accel_bias + sa * noise.normal()
        q = x["motor_angle"] / v.encoder_resolution
        if x["motor_speed"] > 0:
            count = math.floor(q)                 # eq 31: floor turning forward
        elif x["motor_speed"] < 0:
            count = math.ceil(q)                  # ceil turning backward
        elif count is None:
            count = int(math.copysign(math.floor(abs(q) + 0.5), q))  # nearest, first sample
        out["encoder_counts"].append(count)
        out["gyro_raw"].append(register(rate, v.gyro_sensitivity, v.gyro_full_scale))
        out["accel_x_raw"].append(register(ax, v.accel_sensitivity, v.accel_full_scale))
        out["accel_z_raw"].append(register(az, v.accel_sensitivity, v.accel_full_scale))
    return out


def test_the_reference_generator_is_xoshiro256starstar():
    """Known values: splitmix64 from 0 starts 0xE220A8397B1DCDAF (Vigna's reference code),
    and the reference's deviates are standard normal."""
    n = Noise(0)
    assert n.s[0] == 0xE220A8397B1DCDAF
    draws = np.array([n.normal() for _ in range(20000)])
    assert abs(draws.mean()) < 0.03 and abs(draws.std() - 1.0) < 0.02


@pytest.mark.parametrize("scheme,lag", [("gauss-seidel", 0), ("jacobi", 1)])
def test_sensor_readings_are_the_reference_from_sample_zero(scheme, lag):
    v = load_vehicle()
    r = simulate(scenario_from_text(SCENARIO), ssp=project_ssp(), scheme=scheme,
                 parameters={"sensors.seed": SEED, "sensors.noise": True})
    assert r.status == "completed"
    inputs = {n: r[f"sensors.{n}"].values for n in
              ("motor_angle", "motor_speed", "imu_omega", "imu_ax", "imu_az")}
    ref = reference_readings(inputs, v, lag)
    for name, expected in ref.items():
        got = r[f"sensors.{name}"].values
        assert len(got) == 201
        mismatch = np.flatnonzero(np.asarray(got) != np.asarray(expected))
        assert mismatch.size == 0, (name, mismatch[:5], got[mismatch[:5]],
                                    np.asarray(expected)[mismatch[:5]])
    if scheme == "gauss-seidel":
        # the reading at t_1 is not the reading at t_0 again (the same noise on a plant that
        # barely moved in 1 ms)
        g = r["sensors.gyro_raw"].values
        assert g[0] != g[1]
