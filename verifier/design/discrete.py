"""The discrete-time LQG the controller FMU runs (beyond the paper, which stays continuous)."""

from __future__ import annotations

import control
import numpy as np


def zoh(A, B, period: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretisation of (A, B) at ``period`` [s]."""
    sys = control.c2d(control.ss(A, B, np.eye(A.shape[0]), 0), period, method="zoh")
    return np.asarray(sys.A), np.asarray(sys.B)


def dlqr(Ad, Bd, Q, R, period: float) -> np.ndarray:
    """Discrete LQR gain for the sampled cost sum (x^T Q x + u^T R u) * period, which tends to
    the continuous cost of eq 44 as the period tends to 0 (and so K_d to K)."""
    K, _, _ = control.dlqr(Ad, Bd, Q * period, R * period)
    return np.asarray(K)


def closed_loop_matrix(Ad, Bd, K, M, C) -> np.ndarray:
    """Plant (x) current estimator in the state [x_k, xhat_k|k-1] (8x8).

    xhat_k|k = (I - M C) xhat^- + M C x,  u_k = -K xhat_k|k,
    x_k+1 = Ad x + Bd u_k,  xhat^-_k+1 = Ad xhat_k|k + Bd u_k.
    Its eigenvalues are those of Ad - Bd K and of Ad (I - M C) (separation principle).
    """
    n = Ad.shape[0]
    Bd = Bd.reshape(n, -1)
    MC = M @ C
    I_MC = np.eye(n) - MC
    top = np.hstack([Ad - Bd @ K @ MC, -Bd @ K @ I_MC])
    bottom = np.hstack([(Ad - Bd @ K) @ MC, (Ad - Bd @ K) @ I_MC])
    return np.vstack([top, bottom])
