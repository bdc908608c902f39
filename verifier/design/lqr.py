"""State feedback of section V: Bryson's rule (eqs 47-48), LQR (eqs 44-46), pole placement (eq 43)."""

from __future__ import annotations

import control
import numpy as np


def bryson_weights(x_max, u_max, alpha=None, beta=None) -> tuple[np.ndarray, np.ndarray]:
    """Q_x = diag(alpha_i^2 / x_i,max^2), Q_u = diag(beta_i^2 / u_i,max^2) (section V-B).

    With the paper's limits this gives Q = diag(2500, 2.05, 1096, 22.8) and R = 4272, which
    reproduces K of eq 49. The Q printed under eq 48 (2.5, 0.0021, 1.0994, 0.0228) is that
    matrix scaled by 1e-3 while R is left unscaled: a typo in the paper, since that Q with
    R = 4272 does not give eq 49.
    """
    x_max = np.atleast_1d(np.asarray(x_max, dtype=float))
    u_max = np.atleast_1d(np.asarray(u_max, dtype=float))
    n, p = len(x_max), len(u_max)
    alpha = np.full(n, np.sqrt(1.0 / n)) if alpha is None else np.asarray(alpha, float)
    beta = np.full(p, np.sqrt(1.0 / p)) if beta is None else np.asarray(beta, float)
    for name, w in (("alpha", alpha), ("beta", beta)):
        if not np.isclose(np.sum(w ** 2), 1.0):
            raise ValueError(f"sum({name}^2) must be 1 (eq 48), got {np.sum(w ** 2):.6g}")
    return np.diag(alpha ** 2 / x_max ** 2), np.diag(beta ** 2 / u_max ** 2)


def lqr(A, B1, Q, R) -> tuple[np.ndarray, np.ndarray]:
    """K = R^-1 B1^T S with S from the Riccati equation 46; returns (K, closed-loop poles)."""
    K, _, poles = control.lqr(A, B1, Q, R)
    return np.asarray(K), np.asarray(poles)


def placement(A, B1, unstable_to: float = -80.0) -> np.ndarray:
    """K of eq 43: move every open-loop pole with positive real part to ``unstable_to``,
    keep the others where they are."""
    poles = np.linalg.eigvals(A)
    target = np.where(poles.real > 0, unstable_to, poles)
    if np.asarray(B1).shape[1] == 1:
        # Ackermann's formula: single input, and it accepts repeated poles (an undamped
        # vehicle, b_w = 0, has a double pole at 0 that place() refuses)
        return np.asarray(control.acker(A, B1, target))
    return np.asarray(control.place(A, B1, target))
