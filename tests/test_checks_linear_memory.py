"""The blocked range extrema behind tracks and settles (linear memory) against brute-force
references written here: the same verdicts, margins, worst times and settling times, bit
for bit, on signals many blocks and many chunks of ranges long (blocks and chunks made
small so that the brute force stays cheap)."""

import numpy as np
import pytest

from verifier.requirements.checks import range_extrema, settles, tracks
from verifier.requirements.operators import extrema
from verifier.requirements.operators import settles as settles_module
from verifier.requirements.operators import tracks as tracks_module

EDGE = 1e-9
BLOCK, CHUNK = 8, 50


@pytest.fixture(autouse=True)
def small_blocks(monkeypatch):
    monkeypatch.setattr(extrema, "BLOCK", BLOCK)
    for module in (extrema, settles_module, tracks_module):
        monkeypatch.setattr(module, "CHUNK", CHUNK)


def brute_settles(t, y, *, target, band, within, hold, start, stop):
    """F_[0,within] G_[0,hold] (|y - target| <= band), one candidate at a time."""
    inside = [i for i in range(len(t)) if t[i] >= start - EDGE and t[i] <= stop + EDGE]
    tw = [float(t[i]) for i in inside]
    rho = [band - abs(float(y[i]) - target) for i in inside]
    known = min(stop, float(t[-1]))
    best, best_k, first = None, None, None
    for k, tk in enumerate(tw):
        if tk > start + within + EDGE:
            break
        if hold is None:
            h = min(rho[k:])
        elif tk + hold <= known + EDGE:
            h = min(rho[j] for j in range(k, len(tw)) if tw[j] <= tk + hold + EDGE)
        else:
            h = -np.inf
        if best is None or h > best:
            best, best_k = h, k
        if first is None and h >= 0:
            first = k
    return best, best_k, (None if first is None else tw[first] - start)


def brute_tracks(t, y, t_ref, r, *, tolerance, lag):
    """tolerance - max_i min over the lagged reference's range, range by range."""
    worst, at = None, None
    for ti, yi in zip(t, y):
        a, b = max(ti - lag, t_ref[0]), min(ti, t_ref[-1])
        if b < a - EDGE:
            d = np.inf
        else:
            b = max(a, b)
            values = [np.interp(a, t_ref, r), np.interp(b, t_ref, r)]
            values += [rj for tj, rj in zip(t_ref, r) if a < tj < b]
            d = max(0.0, min(values) - yi, yi - max(values))
        if worst is None or d > worst:
            worst, at = d, ti
    return tolerance - worst, at


@pytest.mark.parametrize("band", [0.08, 0.012])    # a pass and a failure
@pytest.mark.parametrize("hold", [None, 0.0, 0.004, 0.2])
def test_settles_equals_brute_force(hold, band):
    rng = np.random.default_rng(3)
    n = 11 * CHUNK + 3 * BLOCK + 5       # many chunks of candidates, a partial block
    t = np.cumsum(rng.uniform(0.5, 1.5, n)) * 1e-3
    y = 0.3 * np.exp(-t / 0.1) * np.cos(90 * t) + 0.01 * rng.normal(size=n)
    start, stop = 0.05, float(t[-1]) - 0.01
    kw = dict(target=0.0, band=band, within=float(t[-1]) - 0.06, hold=hold, start=start,
              stop=stop)
    res = settles(t, y, **kw)
    margin, k, settling = brute_settles(t, y, **kw)
    assert res.margin == margin and res.passed == (margin >= 0)
    assert res.details["settling_time"] == settling
    tw = t[(t >= start - EDGE) & (t <= stop + EDGE)]
    assert res.details["entry_time"] == tw[k]


@pytest.mark.parametrize("lag", [0.0, 0.003, 0.1, 3.0])
def test_tracks_equals_brute_force(lag):
    rng = np.random.default_rng(5)
    n = 9 * CHUNK + BLOCK + 5
    t = np.arange(n) * 1e-3
    t_ref = np.cumsum(rng.uniform(0.1, 2.0, n // 2)) * 2e-3
    r = np.sin(20 * t_ref) + 0.05 * rng.normal(size=len(t_ref))
    y = np.sin(20 * (t - 0.02)) + 0.02 * rng.normal(size=n)
    res = tracks(t, y, t_ref, r, tolerance=0.15, lag=lag)
    margin, at = brute_tracks(t, y, t_ref, r, tolerance=0.15, lag=lag)
    assert res.margin == margin and res.worst_time == at and res.passed == (margin >= 0)


def test_range_extrema_long_and_scattered_ranges():
    """Ranges far longer than a block, and in no order, as np.min/np.max give them."""
    rng = np.random.default_rng(11)
    v = rng.normal(size=5 * BLOCK + 3)
    lo = rng.integers(0, len(v), 3000)
    hi = np.minimum(len(v), lo + rng.integers(0, 4 * BLOCK, 3000))
    mn, mx = range_extrema(v, lo, hi)
    for a, b, x, y in zip(lo, hi, mn, mx):
        assert (x, y) == ((v[a:b].min(), v[a:b].max()) if b > a else (np.inf, -np.inf))
