"""always / never / settles / eventually / no_event against analytic signals."""

import numpy as np
import pytest

from verifier.log.data import Event
from verifier.requirements.checks import always, eventually, never, no_event, settles


def grid(t0, t1, h=1e-3):
    return t0 + h * np.arange(int(round((t1 - t0) / h)) + 1)


def test_always_abs_below_margin_and_worst_time():
    t = grid(0, 10)
    y = 100.0 * np.sin(2 * np.pi * t / 4.0)      # |y| peaks at 100 at t = 1, 3, 5...
    res = always(t, y, below=110.0, absolute=True)
    assert res.passed and res.margin == pytest.approx(10.0, abs=1e-9)
    assert res.worst_time == pytest.approx(1.0, abs=1e-9)
    res = always(t, y, below=90.0, absolute=True)
    assert not res.passed and res.margin == pytest.approx(-10.0, abs=1e-9)


def test_always_two_sided_and_window():
    t = grid(0, 10)
    y = t - 5.0                                     # -5 .. 5
    res = always(t, y, above=-1.5, below=2.0, start=4.5, stop=6.5)
    # window values -0.5 .. 1.5: closest edge is 2.0 - 1.5 = 0.5 at t = 6.5
    assert res.margin == pytest.approx(0.5, abs=1e-9)
    assert res.worst_time == pytest.approx(6.5, abs=1e-9)


def test_never_is_always_of_the_complement():
    t = grid(0, 2)
    y = np.where(t < 1, 0.0, 3.0)
    res = never(t, y, above=2.0)
    assert not res.passed and res.margin == pytest.approx(-1.0)
    assert res.worst_time == pytest.approx(1.0)
    assert never(t, y, above=3.0).passed           # on the threshold is allowed
    assert never(t, y, below=-0.5).margin == pytest.approx(0.5)


def test_nan_violates():
    t = grid(0, 1)
    y = np.zeros_like(t)
    y[500] = np.nan
    res = always(t, y, below=1.0)
    assert not res.passed and res.worst_time == pytest.approx(0.5)


def test_settles_exponential_decay_margin():
    # theta(t) = 30 deg e^{-t/tau}: enters the 2 deg band at t_s = tau ln(15).
    tau = 0.5
    t = grid(0, 10)
    y = 30.0 * np.exp(-t / tau)
    ts = tau * np.log(15.0)
    res = settles(t, y, target=0.0, band=2.0, within=3.0)
    # best entry is the last candidate, t* = 3 s: margin 2 - 30 e^{-6}
    assert res.passed
    assert res.margin == pytest.approx(2.0 - 30.0 * np.exp(-3.0 / tau), abs=1e-9)
    assert res.details["settling_time"] == pytest.approx(ts, abs=1e-3)
    res = settles(t, y, target=0.0, band=2.0, within=1.0)   # t_s = 1.354 s > 1 s
    assert not res.passed
    assert res.margin == pytest.approx(2.0 - 30.0 * np.exp(-1.0 / tau), abs=1e-9)


def test_settles_with_hold_and_a_later_excursion():
    t = grid(0, 10)
    y = np.where(t < 1.0, 5.0, 0.0)
    y = np.where((t > 6.0) & (t < 6.5), 4.0, y)     # leaves the band later
    # stays to the end: fails (the excursion to 4 leaves the 1-wide band by 3)
    res = settles(t, y, target=0.0, band=1.0, within=2.0)
    assert not res.passed and res.margin == pytest.approx(-3.0)
    assert 6.0 < res.worst_time < 6.5
    # hold 3 s: entering at 1 s and staying until 4 s is enough, margin 1
    res = settles(t, y, target=0.0, band=1.0, within=2.0, hold=3.0)
    assert res.passed and res.margin == pytest.approx(1.0)
    assert res.details["settling_time"] == pytest.approx(1.0)


def test_settles_hold_past_the_end_cannot_be_confirmed():
    t = grid(0, 2)
    res = settles(t, np.zeros_like(t), target=0.0, band=1.0, within=1.0, hold=5.0)
    assert not res.passed and res.margin is None


def test_eventually_reaches_a_level():
    t = grid(0, 5)
    y = t.copy()
    res = eventually(t, y, above=3.0, within=4.0)
    assert res.passed and res.margin == pytest.approx(1.0)
    res = eventually(t, y, above=3.0, within=2.0)
    assert not res.passed and res.margin == pytest.approx(-1.0)


def test_no_event():
    t = grid(0, 3)
    flag = (t >= 2.5).astype(int)
    res = no_event(t, flag)
    assert not res.passed and res.worst_time == pytest.approx(2.5)
    assert no_event(t, np.zeros_like(t)).passed
    res = no_event(t, np.zeros_like(t), events=[Event(1.25, "fallen")])
    assert not res.passed and res.worst_time == 1.25
