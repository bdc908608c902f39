"""Nonlinear state-space model of the vehicle, eqs 14-21 of the paper.

State x = [x_t, theta, x_t_dot, theta_dot] (eq 19) in m, rad, m/s, rad/s; input u = T_w, the
total wheel torque of both motors [N m]. Equation 15 is E(q) q_ddot + h(q, q_dot) = H_T [T_w, T_d].

The push disturbance is a horizontal force F [N] at the chassis centre of mass. Its generalised
forces follow from the virtual work F * delta x_cm with x_cm = x_t + l sin(theta) (eq 2):
Q_x = F, Q_theta = F l cos(theta) (``push_model="force"``). The paper instead models any
perturbation as a torque T_d at the pivot (eq 13); ``push_model="torque"`` gives T_d = F l and
no Q_x, for comparison with the paper's figures.
"""

from __future__ import annotations

import numpy as np

from ..vehicle import Vehicle

PUSH_MODELS = ("force", "torque")


def mass_matrix(theta: float, v: Vehicle) -> np.ndarray:
    """E(q) of eq 16 [kg, kg m; kg m, kg m^2]."""
    c = v.m_b * v.l * np.cos(theta)
    return np.array([[v.m_eq, c], [c, v.I_eq]])


def generalized_forces(x, torque: float, v: Vehicle, push_force: float = 0.0,
                       push_model: str = "force") -> np.ndarray:
    """Right-hand side of eq 15 minus h(q, q_dot): [Q_x - h_1, Q_theta - h_2]."""
    _, theta, xd, thd = x[0], x[1], x[2], x[3]
    s = np.sin(theta)
    c = np.cos(theta)
    # eq 17 (with the damping of both wheels, eq 10) and eq 18
    q1 = torque / v.r_w + v.m_b * v.l * thd ** 2 * s - v.n_motors * v.b_w / v.r_w ** 2 * xd
    q2 = -torque + v.m_b * v.g * v.l * s
    if push_model == "force":
        q1 = q1 + push_force
        q2 = q2 + push_force * v.l * c
    elif push_model == "torque":
        q2 = q2 + push_force * v.l
    else:
        raise ValueError(f"push_model must be one of {PUSH_MODELS}, got {push_model!r}")
    return np.array([q1, q2])


def f(x, u: float, v: Vehicle, push_force: float = 0.0, push_model: str = "force") -> np.ndarray:
    """x_dot = f(x, u) of eq 21.

    Parameters
    ----------
    x : array_like, shape (4,)
        [x_t (m), theta (rad), x_t_dot (m/s), theta_dot (rad/s)].
    u : float
        Total wheel torque T_w [N m].
    v : Vehicle
    push_force : float
        Horizontal push at the centre of mass [N].
    push_model : {"force", "torque"}
        How the push enters, see the module docstring.
    """
    x = np.asarray(x, dtype=float)
    qdd = np.linalg.solve(mass_matrix(x[1], v), generalized_forces(x, u, v, push_force, push_model))
    return np.array([x[2], x[3], qdd[0], qdd[1]])
