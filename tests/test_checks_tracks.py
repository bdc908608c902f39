"""The ``tracks`` operator (paper section II: +/-10 cm with 1 s time tolerance) against
analytic cases with exact expected margins, and against a brute-force evaluation."""

import numpy as np
import pytest

from verifier.requirements.checks import RangeExtrema, tracking_distance, tracks

H = 1e-3  # 1 ms samples, as the closed-loop logs


def grid(t0, t1, h=H):
    n = int(round((t1 - t0) / h))
    return t0 + h * np.arange(n + 1)


def sine(t):
    return 0.5 * np.sin(2 * np.pi * t / 15.0)


def test_pure_delay_inside_lag_has_full_margin():
    t = grid(-2.0, 30.0)
    r = sine(t)
    y = sine(t - 0.7)          # 0.7 s delay, lag 1 s: tau = 0.7 matches exactly
    res = tracks(t, y, t, r, tolerance=0.1, lag=1.0, start=0.0, stop=30.0)
    assert res.passed
    assert res.margin == pytest.approx(0.1, abs=1e-12)


def test_pure_delay_beyond_lag_on_a_ramp():
    # r = a t, y = r(t - D) with D > lag: the closest lagged reference value is
    # r(t - lag), so the distance is a (D - lag) everywhere.
    a, D, lag, tol = 0.2, 1.6, 1.0, 0.1
    t = grid(-3.0, 10.0)
    res = tracks(t, a * (t - D), t, a * t, tolerance=tol, lag=lag, start=0.0, stop=10.0)
    assert res.margin == pytest.approx(tol - a * (D - lag), abs=1e-12)   # -0.02 m
    assert not res.passed


def test_sine_delay_beyond_lag_matches_brute_force():
    # On a sine the worst distance is where the slope is largest; no closed form is
    # needed to check the operator: brute force over all reference samples in the window.
    t = grid(-2.0, 20.0, 0.01)
    r, y = sine(t), sine(t - 1.5)
    d, _, _ = tracking_distance(t, y, t, r, 1.0)
    brute = np.empty_like(t)
    for i, ti in enumerate(t):
        taus = t[(t >= ti - 1.0 - 1e-12) & (t <= ti + 1e-12)]
        brute[i] = np.min(np.abs(y[i] - np.interp(taus, t, r)))
    # the exact operator may find a value between samples: never above brute force
    assert np.all(d <= brute + 1e-15)
    mask = (t >= 0)
    # y below the window's range: the minimum is at a sample, the two agree exactly
    assert np.max(d[mask]) == pytest.approx(np.max(brute[mask]), abs=1e-12)
    # analytic: worst at the zero crossing with slope A w: A (sin(w 0.75) - sin(w 0.25))...
    w = 2 * np.pi / 15.0
    # at t where y(t) = r(t-1.5) and r(t-1) straddle the steepest point, the distance is
    # r(t-1) - r(t-1.5) maximised: 2 A sin(w 0.25) cos(w (t - 1.25)) -> 2 A sin(w/4)
    assert np.max(d[mask]) == pytest.approx(2 * 0.5 * np.sin(w * 0.25), abs=1e-6)


@pytest.mark.parametrize("offset, passed", [(0.0999, True), (0.1001, False)])
def test_offset_just_inside_and_outside_tolerance(offset, passed):
    # y = r + c on a sine: d <= c everywhere (tau = 0) and d = c at the crest where no
    # lagged reference value exceeds r(t) (the whole rising half); margin = tol - c.
    t = grid(-2.0, 30.0)
    r = sine(t)
    res = tracks(t, r + offset, t, r, tolerance=0.1, lag=1.0, start=0.0, stop=30.0)
    assert res.passed is passed
    assert res.margin == pytest.approx(0.1 - offset, abs=1e-12)
    # worst where the sine rises (window max is r(t) itself): cos(w t) >= 0
    assert np.cos(2 * np.pi * res.worst_time / 15.0) >= -1e-9


def test_reference_with_a_kink_between_tau_grid_points():
    # r has a peak (kink) at t = 5.0 s: r = A - a |t - 5|. y stays just above the peak
    # value for t in [5.0, 5.9]; the only reference value near y inside the lag window is
    # the peak itself, so the exact distance is y - A wherever the window holds the peak.
    A, a, c = 0.5, 0.4, 0.03
    t = grid(0.0, 10.0)
    r = A - a * np.abs(t - 5.0)
    y = np.where((t >= 5.0) & (t <= 5.9), A + c, r)
    res = tracks(t, y, t, r, tolerance=0.1, lag=1.0, start=0.0, stop=10.0)
    assert res.margin == pytest.approx(0.1 - c, abs=1e-12)
    # and with y = A - c below the peak but above both window ends, the distance is 0:
    # a method that only compared r(t) and r(t - lag) would report a violation.
    y2 = np.where((t >= 5.2) & (t <= 5.8), A - 0.01, r)
    d, _, _ = tracking_distance(t, y2, t, r, 1.0)
    sel = (t >= 5.2) & (t <= 5.8)
    assert np.all(d[sel] == 0.0)
    ends = np.minimum(np.abs(y2 - r), np.abs(y2 - np.interp(t - 1.0, t, r)))
    assert np.all(ends[sel] > 0.05)


def test_kink_between_reference_samples_uses_the_interpolant():
    # reference sampled every 0.1 s with a kink that falls between samples: the exact
    # result is the interpolant's, whose peak is at a sample.
    tr = grid(0.0, 10.0, 0.1)
    r = 1.0 - np.abs(tr - 5.05)     # samples at 5.0 and 5.1 both 0.95
    t = grid(0.0, 10.0)
    y = np.full_like(t, 0.97)
    d, gmin, gmax = tracking_distance(t, y, tr, r, 0.5)
    i = np.searchsorted(t, 5.3)
    assert gmax[i] == pytest.approx(0.95, abs=1e-12)
    assert d[i] == pytest.approx(0.02, abs=1e-12)


def test_worst_point_is_reported_where_the_violation_is():
    t = grid(-2.0, 30.0)
    r = sine(t)
    y = r.copy()
    y[(t > 12.0) & (t < 12.3)] += 0.25
    res = tracks(t, y, t, r, tolerance=0.1, lag=1.0, start=0.0, stop=30.0)
    assert not res.passed
    assert 12.0 < res.worst_time < 12.3
    assert res.margin < -0.1


def test_reference_before_its_first_sample_is_not_assumed():
    t = grid(0.0, 5.0)
    r = 0.1 * t
    y = 0.1 * (t - 0.5)   # delay 0.5 s, but at t = 0 the lagged reference does not exist
    d, _, _ = tracking_distance(t, y, t, r, 1.0)
    assert d[0] == pytest.approx(0.05, abs=1e-12)
    assert d[-1] == pytest.approx(0.0, abs=1e-12)


def test_range_extrema_matches_numpy():
    rng = np.random.default_rng(3)
    v = rng.normal(size=1000)
    lo = rng.integers(0, 1000, size=500)
    hi = np.minimum(1000, lo + rng.integers(0, 300, size=500))
    mn, mx = RangeExtrema(v).query(lo, hi)
    for a, b, x, z in zip(lo, hi, mn, mx):
        if b > a:
            assert x == v[a:b].min() and z == v[a:b].max()
        else:
            assert x == np.inf and z == -np.inf


def test_tracks_on_30000_samples_is_vectorised():
    t = grid(0.0, 30.0)
    r = sine(t)
    y = r + 0.01 * np.sin(50 * t)
    res = tracks(t, y, t, r, tolerance=0.1, lag=1.0)
    assert res.passed and 0.09 - 1e-9 <= res.margin <= 0.1
    assert len(res.plot["lower"]) == len(t)
