"""The vehicle model against the paper's own numbers (section III-E) and its linearisation."""

import numpy as np
import pytest

from verifier.model import f, linearize, transfer_function
from verifier.model.linear import measurement_matrix, measurement_matrix_paper

PAPER_POLES = [-40.3815, -7.5366, 0.0, 8.1626]  # section III-E


def test_open_loop_poles_match_paper(vehicle):
    A, _ = linearize(vehicle)
    poles = np.sort(np.linalg.eigvals(A).real)
    for ours, paper in zip(poles, sorted(PAPER_POLES)):
        if paper == 0.0:
            assert abs(ours) < 1e-9
        else:
            assert ours == pytest.approx(paper, rel=5e-3)


def test_transfer_function_eq29(vehicle):
    # H(s) = (76.58 s^2 - 3975) / (s (s^3 + 39.76 s^2 - 86.8 s - 2484))
    tf = transfer_function(vehicle)
    num = np.asarray(tf.num[0][0], float)
    den = np.asarray(tf.den[0][0], float)
    lead = den[0]
    num, den = num / lead, den / lead
    assert num[0] == pytest.approx(76.58, rel=1e-2)
    assert abs(num[1]) < 1e-6 * abs(num[0])
    assert num[2] == pytest.approx(-3975, rel=1e-2)
    assert np.allclose(den[:4], [1, 39.76, -86.8, -2484], rtol=1e-2)
    assert abs(den[4]) < 1e-6 * abs(den[3])  # the free integrator of x_t


def _jacobian(fun, x0, eps):
    cols = []
    for i in range(len(x0)):
        dx = np.zeros(len(x0))
        dx[i] = eps
        cols.append((fun(x0 + dx) - fun(x0 - dx)) / (2 * eps))
    return np.array(cols).T


def test_linearisation_matches_finite_difference_jacobian(vehicle):
    A, B = linearize(vehicle)
    x0 = np.zeros(4)
    JA = _jacobian(lambda x: f(x, 0.0, vehicle), x0, 1e-6)
    JB = _jacobian(lambda u: f(x0, u[0], vehicle), np.zeros(1), 1e-6)
    # torque-at-pivot disturbance T_d is the second input column of eq 18
    JD = _jacobian(lambda d: f(x0, 0.0, vehicle, push_force=d[0] / vehicle.l,
                               push_model="torque"), np.zeros(1), 1e-6)
    # element-wise: every non-zero entry to 1e-6 relative, structural zeros to round-off
    for J, M in ((JA, A), (JB[:, 0], B[:, 0]), (JD[:, 0], B[:, 1])):
        nz = np.abs(M) > 0
        assert np.all(np.abs(J[nz] - M[nz]) <= 1e-6 * np.abs(M[nz]))
        assert np.all(np.abs(J[~nz]) <= 1e-9)


def test_push_force_enters_through_virtual_work_at_the_centre_of_mass(vehicle):
    """Q = J^T F with J = d x_cm / d q, where x_cm(q) = x_t + l sin(theta) is eq 2; J is
    taken by finite differences of that position, independent of the model's own formula."""
    from verifier.model.nonlinear import mass_matrix
    F = 2.0
    for theta in (0.0, 0.3, -1.1):
        q = np.array([0.4, theta])
        x_cm = lambda q: q[0] + vehicle.l * np.sin(q[1])  # noqa: E731
        eps = 1e-6
        J = np.array([(x_cm(q + d) - x_cm(q - d)) / (2 * eps) for d in np.eye(2) * eps])
        x = np.array([q[0], q[1], 0.1, -0.2])
        qdd_push = f(x, 0.0, vehicle, push_force=F)[2:] - f(x, 0.0, vehicle)[2:]
        assert mass_matrix(theta, vehicle) @ qdd_push == pytest.approx(J * F, rel=1e-8)


def test_upright_is_equilibrium_and_hanging_is_stable(vehicle):
    assert np.allclose(f(np.zeros(4), 0.0, vehicle), 0.0)
    # theta = pi: linearised theta dynamics oscillate (imaginary eigenvalues, damped by b_w)
    eps = 1e-6
    x0 = np.array([0.0, np.pi, 0.0, 0.0])
    J = _jacobian(lambda x: f(x, 0.0, vehicle), x0, eps)
    assert np.all(np.linalg.eigvals(J).real <= 1e-9)


def test_observability_needs_x_t(vehicle):
    import control
    A, _ = linearize(vehicle)
    for C in (measurement_matrix(vehicle), measurement_matrix_paper(vehicle)):
        assert np.linalg.matrix_rank(control.obsv(A, C)) == 4
        assert np.linalg.matrix_rank(control.obsv(A, C[1:])) < 4  # section VI-A
