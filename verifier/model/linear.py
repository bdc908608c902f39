"""LTI model at the upright equilibrium, eqs 22-29, and the measurement matrices of eq 52."""

from __future__ import annotations

import numpy as np

from ..vehicle import Vehicle


def linearize(v: Vehicle) -> tuple[np.ndarray, np.ndarray]:
    """A (4x4) and B (4x2, columns T_w and T_d) of eq 28 from E, F, G, H_T of eq 25.

    ``B[:, :1]`` is B_1, the torque input used by the controller (section V-A).
    """
    E = np.array([[v.m_eq, v.m_b * v.l], [v.m_b * v.l, v.I_eq]])
    F = np.array([[v.n_motors * v.b_w / v.r_w ** 2, 0.0], [0.0, 0.0]])
    G = np.array([[0.0, 0.0], [0.0, -v.m_b * v.g * v.l]])
    H = np.array([[1.0 / v.r_w, 0.0], [-1.0, 1.0]])
    Ei = np.linalg.inv(E)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-Ei @ G, -Ei @ F]])
    B = np.vstack([np.zeros((2, 2)), Ei @ H])
    return A, B


def measurement_matrix(v: Vehicle) -> np.ndarray:
    """C of the measurements the controller forms, in SI: y = [x_enc, theta_acc, theta_dot_gyro].

    The motor stator is fixed to the chassis, so the encoder reads the wheel angle relative to
    the chassis, phi_m = N (x_t / r_w - theta); converted back to metres it is
    x_enc = r_w phi_m / N = x_t - r_w theta. The paper's eq 52 omits the -r_w theta term (it
    treats phi_m as proportional to x_t alone); see :func:`measurement_matrix_paper`.
    """
    return np.array([[1.0, -v.r_w, 0.0, 0.0],
                     [0.0, 1.0, 0.0, 0.0],
                     [0.0, 0.0, 0.0, 1.0]])


def measurement_matrix_paper(v: Vehicle) -> np.ndarray:
    """C of eq 52 verbatim: encoder row 12*4*34/r_w (counts per metre up to 2 pi), theta, theta_dot."""
    counts = v.encoder_pulses * v.encoder_edges * v.gear_ratio / v.r_w
    return np.array([[counts, 0.0, 0.0, 0.0],
                     [0.0, 1.0, 0.0, 0.0],
                     [0.0, 0.0, 0.0, 1.0]])


def transfer_function(v: Vehicle):
    """H(s) = X_t(s) / T_w(s) of eq 29 as a python-control TransferFunction (minimal: the
    common factors of the state-space realisation cancel to the paper's 2nd/4th order form)."""
    import control

    A, B = linearize(v)
    C = np.array([[1.0, 0.0, 0.0, 0.0]])
    tf = control.ss2tf(A, B[:, :1], C, np.zeros((1, 1)))
    return control.minreal(tf, verbose=False)
