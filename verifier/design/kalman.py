"""Estimator of section VI: measurement noise from the sensor models (section IV) and Kalman
filters, continuous (eqs 56-62) and discrete (the one the controller FMU runs)."""

from __future__ import annotations

import control
import numpy as np
import scipy.linalg

from ..vehicle import Vehicle


def measurement_variances(v: Vehicle, sample_rate: float, accel_motion_std: float = 0.0
                          ) -> np.ndarray:
    """Per-sample variances of y = [x_enc (m), theta_acc (rad), theta_dot_gyro (rad/s)].

    - Encoder: uniform quantisation error of eq 32, sigma^2 = Delta^2 / 12, with Delta of eq 30
      converted from the motor shaft to metres of travel (x Delta r_w / N).
    - Gyro: white noise of one-sided amplitude spectral density d sampled at f_s has variance
      d^2 f_s / 2 (the Nyquist band). The paper's eq 37 integrates over 10 Hz instead.
    - Accelerometer tilt: near upright theta = atan2(-a_x, a_z) ~ -a_x / g, so the tilt variance
      is the a_x noise variance (d^2 f_s / 2, f_s the accelerometer rate) over g^2; plus
      ``accel_motion_std^2`` for the chassis' own acceleration, which the accelerometer cannot
      tell apart from gravity.
    """
    dx = v.encoder_resolution * v.r_w / v.gear_ratio
    fs_acc = min(sample_rate, v.accel_sample_rate)
    var_acc = v.accel_noise_density ** 2 * fs_acc / 2 / v.g ** 2 + accel_motion_std ** 2
    var_gyro = v.gyro_noise_density ** 2 * sample_rate / 2
    return np.array([dx ** 2 / 12, var_acc, var_gyro])


def process_noise(intensities) -> np.ndarray:
    """R_v = diag(intensities): independent white process noise on each state (eq 56)."""
    return np.diag(np.asarray(intensities, dtype=float))


def kalman_continuous(A, C, Rv, Rw) -> tuple[np.ndarray, np.ndarray]:
    """L = P C^T R_w^-1 with P from eq 59. ``Rw`` is the continuous intensity. Returns (L, poles)."""
    L, _, poles = control.lqe(A, np.eye(A.shape[0]), C, Rv, Rw)
    return np.asarray(L), np.asarray(poles)


def kalman_discrete(Ad, C, Qd, Rd) -> tuple[np.ndarray, np.ndarray]:
    """Measurement-update gain M of the current-estimator Kalman filter and the a-priori
    covariance P (discrete Riccati equation):

        x_k|k = x_k|k-1 + M (y_k - C x_k|k-1),  M = P C^T (C P C^T + R_d)^-1.
    """
    P = scipy.linalg.solve_discrete_are(Ad.T, C.T, Qd, Rd)
    M = P @ C.T @ np.linalg.inv(C @ P @ C.T + Rd)
    return M, P
