"""Defects of the check operators found against RTAMT's robustness semantics: a `settles`
hold that fits before the window's end counts even when the window ends between samples;
`always` on data that do not cover its window is no pass; `until < from` is refused in the
Python API as a negative lag is; the range extrema agree with brute force.

The truth is the definition evaluated by brute force over the samples (a Python loop over
every candidate entry time and every range), not the vectorised code."""

from __future__ import annotations

import numpy as np
import pytest

from verifier.requirements.checks import always, range_extrema, settles, tracks


def brute_settles(t, y, *, target, band, within, hold, start, stop):
    """max over entry samples t* <= start + within whose [t*, t* + hold] ends before
    min(stop, t[-1]) of min over the window's samples in [t*, t* + hold] of band - |y - target|;
    None when no candidate fits."""
    eps = 1e-9
    inwin = [i for i in range(len(t)) if start - eps <= t[i] <= stop + eps]
    known = min(stop, t[-1])
    best = None
    for i in inwin:
        if t[i] > start + within + eps or t[i] + hold > known + eps:
            continue
        vals = [band - abs(y[j] - target) for j in inwin if t[i] - eps <= t[j] <= t[i] + hold + eps]
        m = min(vals)
        best = m if best is None else max(best, m)
    return best


def test_issue_repro_stop_between_samples():
    t = np.arange(21) * 0.01
    y = (t < 0.0499) * 1.0
    kw = dict(target=0, band=0.1, within=0.05, hold=0.045, start=0)
    assert settles(t, y, stop=0.1, **kw).passed
    assert settles(t, y, stop=0.099, **kw).passed      # was False
    assert settles(t, y, stop=0.099, **kw).margin == pytest.approx(0.1)


def test_settles_equals_brute_force_for_stops_between_samples():
    rng = np.random.default_rng(7)
    for trial in range(60):
        n = int(rng.integers(15, 40))
        t = np.cumsum(rng.uniform(0.005, 0.02, n))
        y = np.cumsum(rng.normal(0, 0.05, n))
        start = float(t[int(rng.integers(0, 4))])
        stop = float(rng.uniform(t[n // 2], t[-1] + 0.01))
        within = float(rng.uniform(0, (stop - start) / 2))
        hold = float(rng.uniform(0, (stop - start) / 2))
        kw = dict(target=float(y[0]), band=0.1, within=within, hold=hold, start=start,
                  stop=stop)
        want = brute_settles(t, y, **kw)
        got = settles(t, y, **kw)
        if want is None:
            assert got.margin is None and not got.passed
        else:
            assert got.margin == pytest.approx(want, abs=1e-12), trial
            assert got.passed == (want >= 0)


def test_always_on_data_not_covering_the_window_is_not_a_pass():
    t = np.arange(0, 5.001, 0.01)
    y = np.zeros_like(t)
    res = always(t, y, below=1.0, start=0.0, stop=10.0)
    assert not res.passed and res.margin is None
    assert "before the window's end" in res.message
    assert res.details["partial_margin"] == pytest.approx(1.0)
    # a violation found on the data there is a measured failure and keeps its margin
    y[100] = 3.0
    res = always(t, y, below=1.0, start=0.0, stop=10.0)
    assert not res.passed and res.margin == pytest.approx(-2.0)
    # a covered window is judged as before
    assert always(t, np.zeros_like(t), below=1.0, start=0.0, stop=5.0).passed


def test_until_before_from_raises_like_a_negative_lag():
    t = np.arange(0, 1.001, 0.01)
    y = np.zeros_like(t)
    with pytest.raises(ValueError, match="after its end"):
        always(t, y, below=1.0, start=0.8, stop=0.2)
    with pytest.raises(ValueError, match="after its end"):
        settles(t, y, target=0, band=1, within=0.1, hold=0.1, start=0.8, stop=0.2)
    with pytest.raises(ValueError, match="after its end"):
        tracks(t, y, t, y, tolerance=0.1, lag=0.1, start=0.8, stop=0.2)
    with pytest.raises(ValueError):
        tracks(t, y, t, y, tolerance=0.1, lag=-0.1)


def test_range_extrema_equal_brute_force():
    rng = np.random.default_rng(3)
    for n in (1, 2, 3, 7, 64, 65, 300):
        v = rng.normal(size=n)
        lo = rng.integers(0, n + 1, 200)
        hi = rng.integers(0, n + 1, 200)
        mn, mx = range_extrema(v, lo, hi)
        for a, b, x, z in zip(lo, hi, mn, mx):
            if b <= a:
                assert x == np.inf and z == -np.inf
            else:
                assert x == v[a:b].min() and z == v[a:b].max()
        only_min, none = range_extrema(v, lo, hi, maximum=False)
        assert none is None and np.array_equal(only_min, mn)
