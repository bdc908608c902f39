"""``verify design --format json`` carries the documented keys with the paper's numbers."""

import json
import subprocess
import sys

import pytest


def _design_json(*args):
    proc = subprocess.run([sys.executable, "-m", "verifier.cli", "design", "--format", "json", *args],
                          capture_output=True, text=True, check=True)
    return json.loads(proc.stdout)


def test_json_keys_and_values():
    d = _design_json()
    for key in ("open_loop_poles", "transfer_function", "controllable", "observable", "lqr",
                "placement", "kalman", "discrete"):
        assert key in d
    assert set(d["transfer_function"]) >= {"num", "den"}
    assert set(d["lqr"]) >= {"Q", "R", "K", "closed_loop_poles"}
    assert set(d["discrete"]) >= {"period", "K", "L", "closed_loop_poles"}
    assert d["controllable"] is True and d["observable"] is True
    assert d["lqr"]["K"] == pytest.approx([-0.7650, -0.6428, -0.3304, -0.1098], rel=5e-3)
    # complex numbers as [re, im]
    assert all(len(p) == 2 for p in d["open_loop_poles"])
    assert max(abs(complex(*p)) for p in d["discrete"]["closed_loop_poles"]) < 1
    assert d["discrete"]["period"] == pytest.approx(1e-3)


def test_period_option():
    assert _design_json("--period", "2 ms")["discrete"]["period"] == pytest.approx(2e-3)


def test_text_format_runs():
    out = subprocess.run([sys.executable, "-m", "verifier.cli", "design"], capture_output=True,
                         text=True, check=True).stdout
    assert "-0.7650" in out and "stable" in out
