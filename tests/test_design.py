"""Controller design against the paper's numbers (sections V and VI) and discrete-time checks."""

import math

import numpy as np
import pytest

from verifier.design import DesignInputs, bryson_weights, design_controller
from verifier.design.discrete import dlqr, zoh

PAPER_K_LQR = [-0.7650, -0.6428, -0.3304, -0.1098]         # eq 49
PAPER_LQR_POLES = [-75.8387, -10.6379, -3.9077, -0.9645]   # section V-B
PAPER_K_PLACE = [0.0, -2.4352, -1.5771, -0.2983]           # eq 43


@pytest.fixture(scope="module")
def design(vehicle):
    return design_controller(vehicle)


def test_bryson_rule_as_stated_in_text():
    # q_i = alpha_i^2 / x_max^2 with alpha_i^2 = 0.25; rho = 1 / 0.0153^2 (section V-B)
    Q, R = bryson_weights([0.01, math.radians(20), 0.0151, 2 * math.pi / 60], 0.0153)
    assert np.diag(Q) == pytest.approx([2500, 2.052, 1096.4, 22.80], rel=1e-3)
    assert R[0, 0] == pytest.approx(4.2719e3, rel=1e-4)


def test_bryson_weights_must_sum_to_one():
    with pytest.raises(ValueError):
        bryson_weights([1, 1], 1, alpha=[1, 1])


def test_lqr_gain_eq49(design):
    assert design.K_lqr == pytest.approx(PAPER_K_LQR, rel=5e-3)


def test_lqr_closed_loop_poles(design):
    poles = np.sort(design.lqr_poles.real)
    assert poles == pytest.approx(sorted(PAPER_LQR_POLES), rel=1e-2)
    assert np.all(np.abs(design.lqr_poles.imag) < 1e-9)


def test_pole_placement_eq43(design):
    assert abs(design.K_place[0]) < 1e-6
    assert design.K_place[1:] == pytest.approx(PAPER_K_PLACE[1:], rel=1e-2)
    poles = np.sort(np.linalg.eigvals(design.A - design.B[:, :1] @ design.K_place[None, :]).real)
    open_loop = np.sort(design.open_loop_poles.real)
    assert poles == pytest.approx(sorted([-80.0, *open_loop[:3]]), abs=1e-6)


def test_ranks(design):
    assert design.controllable_rank == 4
    assert design.observable_rank == 4
    assert design.observable_rank_without_x == 3


def test_continuous_kalman_is_stable(design):
    assert np.all(design.kalman_poles.real < 0)
    assert np.sort_complex(design.kalman_poles) == pytest.approx(
        np.sort_complex(np.linalg.eigvals(design.A - design.L @ design.C)), rel=1e-6)


def test_kalman_gain_solves_eq59_and_eq61(design):
    """L = P C^T Rw^-1 (eq 61) with P solving eq 59; checked by the residual of eq 59 itself,
    relative to the size of its terms. With L = P C^T Rw^-1 eq 59 reads
    (A - LC) P + P (A - LC)^T + L Rw L^T + Rv = 0 (the sign of the L Rw L^T term printed in
    the paper is a typo: only + gives A P + P A^T - P C^T Rw^-1 C P + Rv = 0)."""
    A, C, Rv, Rw, L = design.A, design.C, design.Rv, design.Rw, design.L
    P_full = scipy_are(A, C, Rv, Rw)
    Acl = A - L @ C
    terms = [Acl @ P_full, P_full @ Acl.T, L @ Rw @ L.T, Rv]
    residual = sum(terms)
    assert np.max(np.abs(residual)) <= 1e-8 * max(np.max(np.abs(t)) for t in terms)


def scipy_are(A, C, Rv, Rw):
    import scipy.linalg
    return scipy.linalg.solve_continuous_are(A.T, C.T, Rv, Rw)


def test_measurement_variances_from_sensor_models(vehicle):
    from verifier.design.kalman import measurement_variances
    fs = 1000.0
    var = measurement_variances(vehicle, fs)
    delta_x = 2 * math.pi / 48 * 0.032 / 34          # eq 30, in metres of travel
    assert var[0] == pytest.approx(delta_x ** 2 / 12)  # eq 32
    gyro = math.radians(0.005) ** 2 * fs / 2
    assert var[2] == pytest.approx(gyro)
    acc = (400e-6) ** 2 * fs / 2 * (9.80665 / 9.81) ** 2
    assert var[1] == pytest.approx(acc, rel=1e-9)


def test_discrete_closed_loop_is_stable(design):
    assert design.discrete_stable
    assert np.max(np.abs(design.discrete_poles)) < 1.0
    # separation principle: eigenvalues are those of Ad - Bd K and Ad (I - M C)
    expected = np.concatenate([
        np.linalg.eigvals(design.Ad - np.outer(design.Bd, design.K)),
        np.linalg.eigvals(design.Ad @ (np.eye(4) - design.M @ design.C))])
    assert np.sort_complex(design.discrete_poles) == pytest.approx(np.sort_complex(expected),
                                                                   abs=1e-8)


def test_discrete_lqr_converges_to_continuous(design):
    A, B1, Q, R = design.A, design.B[:, :1], design.Q, design.R
    errors = []
    for period in (1e-2, 1e-3, 1e-4, 1e-5):
        Ad, Bd = zoh(A, B1, period)
        Kd = dlqr(Ad, Bd, Q, R, period).ravel()
        errors.append(np.max(np.abs(Kd - design.K_lqr)) / np.max(np.abs(design.K_lqr)))
    assert all(b < a for a, b in zip(errors, errors[1:]))
    assert errors[-1] < 1e-3


def test_zoh_is_exact_for_constant_input(design):
    import scipy.integrate
    A, B1 = design.A, design.B[:, 0]
    Ad, Bd = zoh(A, design.B[:, :1], 1e-3)
    x0 = np.array([0.0, 0.05, 0.1, -0.2])
    sol = scipy.integrate.solve_ivp(lambda t, x: A @ x + B1 * 0.01, (0, 1e-3), x0,
                                    rtol=1e-12, atol=1e-14)
    assert Ad @ x0 + Bd[:, 0] * 0.01 == pytest.approx(sol.y[:, -1], abs=1e-11)


def test_redesign_is_one_call(vehicle):
    slow = design_controller(vehicle, DesignInputs(period=5e-3))
    assert slow.period == 5e-3 and slow.discrete_stable
    heavier = design_controller(vehicle.with_values(m_b=0.8), DesignInputs())
    assert not np.allclose(heavier.K, design_controller(vehicle).K)


def test_design_inputs_from_quantities():
    import math

    import pytest

    from verifier.design import DesignInputs
    from verifier.errors import InputError
    d = DesignInputs.from_quantities(period="2 ms", x_max=["2 cm", "20 deg", "1.51 cm/s",
                                                           "1 rpm"], u_max="15.3 mN*m")
    assert d.period == pytest.approx(2e-3) and d.u_max == pytest.approx(0.0153)
    assert d.x_max == pytest.approx((0.02, math.radians(20), 0.0151, 2 * math.pi / 60))
    assert d.placement_pole == DesignInputs().placement_pole
    with pytest.raises(InputError, match="missing unit"):
        DesignInputs.from_quantities(period=0.002)
