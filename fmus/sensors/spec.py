"""Sensors FMU: incremental encoder (eqs 30-31), MEMS gyro (eq 34) and accelerometer x/z.

All sensors sample at ``sample_period``; the outputs are the raw integer readings the
microcontroller would see (encoder counts, int16 IMU registers), held between samples.
Noise: white Gaussian with variance ``noise_density^2 * fs / 2`` per sample, i.e. a one-sided
amplitude spectral density integrated over the Nyquist band of the sample rate
``fs = 1 / sample_period``. (The paper's eq 35 value 7.64e-6 (rad/s)^2 corresponds to
``density^2 * fs`` with fs = 1 kHz, twice this band.)
"""

from __future__ import annotations

from verifier.fmubuild.spec import (InternalField, ModelSpec, output, param, real_input,
                                    vehicle_param)

GYRO = ("imu_omega", "gyro_sensitivity", "gyro_full_scale", "gyro_noise_density", "gyro_bias",
        "gyro_dynamics", "gyro_natural_frequency", "gyro_damping", "noise", "seed",
        "sample_period")
ACCEL = ("accel_sensitivity", "accel_full_scale", "accel_noise_density", "noise", "seed",
         "sample_period")


def spec(vehicle, design=None) -> ModelSpec:
    v = vehicle
    variables = (
        # -- inputs (plant outputs) -------------------------------------------------------
        real_input("motor_angle", 0.0, "rad", "Motor-shaft angle relative to the chassis"),
        real_input("motor_speed", 0.0, "rad/s", "Motor-shaft speed (sign selects eq 31 branch)"),
        real_input("imu_omega", 0.0, "rad/s", "True angular rate at the IMU (y axis)"),
        real_input("imu_ax", 0.0, "m/s2", "True specific force along the IMU x axis"),
        real_input("imu_az", 0.0, "m/s2", "True specific force along the IMU z axis"),
        # -- parameters -------------------------------------------------------------------
        param("sample_period", 1.0 / v.accel_sample_rate, "s",
              "Sample period of all sensors; samples at t0 + k sample_period", gt=0.0),
        vehicle_param(v, "encoder_resolution", "Delta of eq 30: motor-shaft angle per count"),
        vehicle_param(v, "gyro_sensitivity", "Gyro LSB per rad/s"),
        param("gyro_full_scale", v.gyro_full_scale, "rad/s",
              "Gyro full-scale range; readings saturate here and at the int16 limits", gt=0.0),
        param("gyro_noise_density", v.gyro_noise_density, "rad/s/sqrt(Hz)",
              "Gyro rate noise amplitude spectral density [rad/s/sqrt(Hz)]; "
              "variance per sample = density^2 / (2 sample_period)", min=0.0),
        param("gyro_bias", v.gyro_bias, "rad/s", "Gyro static bias"),
        param("gyro_dynamics", False, None,
              "true: second-order Butterworth mechanical mode of eq 34 before sampling "
              "(integrated exactly); false: ideal"),
        param("gyro_natural_frequency", v.gyro_natural_frequency, "Hz",
              "Natural frequency of the gyro's mass-spring mode (eq 34)", gt=0.0),
        param("gyro_damping", v.gyro_damping, "1", "Damping ratio of eq 34", gt=0.0),
        vehicle_param(v, "accel_sensitivity", "Accelerometer LSB per m/s^2"),
        param("accel_full_scale", v.accel_full_scale, "m/s2",
              "Accelerometer full-scale range; readings saturate here and at the int16 limits",
              gt=0.0),
        param("accel_noise_density", v.accel_noise_density, "m/s2/sqrt(Hz)",
              "Accelerometer noise amplitude spectral density [m/s^2/sqrt(Hz)], each axis; "
              "variance per sample = density^2 / (2 sample_period)", min=0.0),
        param("accel_bias_x", v.accel_bias, "m/s2", "Accelerometer x-axis static bias"),
        param("accel_bias_z", v.accel_bias, "m/s2", "Accelerometer z-axis static bias"),
        param("noise", True, None, "true: add the white measurement noise; false: noiseless"),
        param("seed", 1, None,
              "Seed of the noise generator (xoshiro256** seeded by splitmix64, Gaussian by "
              "the polar method); the same seed gives the same samples bit for bit",
              min=0, max=2**31 - 1),
        # -- outputs ----------------------------------------------------------------------
        output("encoder_counts", None,
               "Encoder count: floor(motor_angle / Delta) turning forward, ceil turning "
               "backward, held when still (eq 31); nearest count at the first sample",
               type="Integer", initial_depends=("motor_angle", "motor_speed",
                                                "encoder_resolution")),
        output("gyro_raw", None, "Gyro y-axis int16 reading (LSB)", type="Integer",
               initial_depends=GYRO),
        output("accel_x_raw", None, "Accelerometer x-axis int16 reading (LSB)", type="Integer",
               initial_depends=("imu_ax", "accel_bias_x") + ACCEL),
        output("accel_z_raw", None, "Accelerometer z-axis int16 reading (LSB)", type="Integer",
               initial_depends=("imu_az", "accel_bias_z") + ACCEL),
    )
    return ModelSpec(
        model_identifier="Sensors",
        model_name="Sensors",
        description="Incremental encoder (eq 31), MEMS gyro (eq 34, optional) and accelerometer "
                    "x/z with seeded white noise, int16 quantisation and saturation",
        variables=variables,
        internal=(
            InternalField("rng", "uint64_t", 4, "xoshiro256** state"),
            InternalField("spare", "double", 1, "second normal deviate of the polar method"),
            InternalField("has_spare", "int", 1, "spare is valid"),
            InternalField("next_k", "int64_t", 1, "index of the next sample instant"),
            InternalField("count", "int32_t", 1, "last encoder count"),
            InternalField("has_count", "int", 1, "an encoder count exists"),
            InternalField("filt", "double", 2, "gyro mode state [rate, rate derivative]"),
            InternalField("filt_time", "double", 1, "time of filt"),
            InternalField("out", "int32_t", 4, "held readings: counts, gyro, accel x, accel z"),
        ),
    )
