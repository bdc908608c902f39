"""The Python API with units: checks convert quantities to the signal's own unit (a bare
number is in that unit), verify_file works on a requirement file held in memory, and the
README's Python example runs as written."""

import math
import re
from pathlib import Path

import numpy as np
import pint
import pytest

from verifier import check
from verifier.log.data import Signal

ROOT = Path(__file__).resolve().parents[1]

T = np.linspace(0.0, 2.0, 2001)
#: a gearbox speed in rpm, as plant.gearbox_speed_rpm is declared: peak |value| 100 rpm
RPM = Signal(T, -100.0 * np.sin(2 * np.pi * T), "rpm")


def test_bounds_are_converted_with_the_signals_unit():
    truth = 110.0 - np.max(np.abs(RPM.values))               # 10 rpm, by hand
    other_registry = pint.UnitRegistry()
    for bound in ("110 rpm", 110, 110.0, "11.519173063162574 rad/s", "660 deg/s",
                  110 * other_registry.rpm):
        res = check.always(RPM, below=bound, absolute=True)
        assert res.passed and res.unit == "rpm"
        assert res.margin == pytest.approx(truth, rel=1e-9), bound
    assert res.margin_quantity.to("rad/s").magnitude == pytest.approx(truth * 2 * math.pi / 60)
    # a bare number is the signal's unit, not SI: 11.5 "rad/s" written bare is 11.5 rpm
    bare = check.always(RPM, below=110 * 2 * math.pi / 60, absolute=True)
    assert not bare.passed
    assert bare.margin == pytest.approx(110 * 2 * math.pi / 60 - 100.0, rel=1e-9)


def test_a_bound_of_the_wrong_dimension_is_refused():
    with pytest.raises(ValueError, match=r"below='3 m' cannot be expressed in rpm"):
        check.always(RPM, below="3 m")
    with pytest.raises(ValueError, match="not a quantity"):
        check.always(RPM, below="fast")


def test_arrays_need_unit_for_a_quantity():
    with pytest.raises(ValueError, match="unit= with arrays"):
        check.always(RPM.t, RPM.values, below="110 rpm")
    a = check.always(RPM.t, RPM.values, unit="rpm", below="110 rpm", absolute=True)
    b = check.always(RPM.t, RPM.values, below=110, absolute=True)
    assert a.margin == pytest.approx(b.margin) == pytest.approx(10.0)


def test_times_are_quantities_or_seconds():
    tilt = Signal(T, np.radians(10.0) * np.exp(-T / 0.2), "rad")   # below 2 deg from 0.322 s
    settle_at = 0.2 * math.log(10 / 2)
    for within in ("400 ms", 0.4, "0.4 s"):
        res = check.settles(tilt, target="0 deg", band="2 deg", within=within)
        assert res.passed and res.unit == "rad"
        # robust margin: the best entry is the latest allowed (t = 0.4 s), after which the
        # decaying tilt is largest at its start: 2 deg - 10 deg e^{-0.4/0.2}
        assert res.margin == pytest.approx(np.radians(2.0 - 10.0 * math.exp(-2.0)), abs=1e-9)
    assert not check.settles(tilt, target="0 deg", band="2 deg", within="300 ms").passed
    assert settle_at == pytest.approx(0.3219, abs=1e-4)


def test_tracks_converts_the_reference_to_the_signals_unit():
    x = Signal(T, 0.5 * np.sin(T), "m")
    ref_cm = Signal(T, 100 * 0.5 * np.sin(T) + 3.0, "cm")             # 3 cm off, in cm
    res = check.tracks(x, ref_cm, tolerance="10 cm", lag="0 s")
    assert res.unit == "m" and res.margin == pytest.approx(0.10 - 0.03, abs=1e-12)
    same = check.tracks(x.t, x.values, ref_cm.t, ref_cm.values / 100, tolerance=0.1, lag=0.0)
    assert same.margin == pytest.approx(res.margin, abs=1e-12)


def test_no_event_on_a_signal():
    flag = Signal(T, T > 1.5, "", type="Boolean")
    res = check.no_event(flag)
    assert not res.passed and res.worst_time == pytest.approx(T[T > 1.5][0])


SWEEP_REQ = """id: in_memory
title: A requirement file that is not on disk
scenario:
  duration: 0.3 s
  setpoint: {kind: constant, value: 0 m}
  initial_state: {theta: 2 deg}
sweep:
  initial_state.theta: [1 deg, 3 deg]
requirements:
  - id: tilt
    text: the tilt stays below 5 deg
    always: {signal: plant.theta, abs: true, below: 5 deg}
"""


@pytest.mark.parametrize("jobs", [1, 2])
def test_verify_file_on_an_in_memory_file(tmp_path, jobs):
    """The worker processes get the text, not a path to re-read (there is none)."""
    from verifier.requirements import requirement_file_from_text, verify_file

    rf = requirement_file_from_text(SWEEP_REQ)
    assert not Path(rf.path).exists()
    outcome, _ = verify_file(rf, tmp_path / "o", jobs=jobs)
    assert outcome.passed and len(outcome.sweep) == 2
    # each point's margin is 5 deg minus the peak tilt of a run of that point, simulated
    # here through the facade and measured on its samples
    import verifier
    for point, theta0 in zip(outcome.sweep, (1, 3)):
        run = verifier.simulate({"duration": "0.3 s", "setpoint": {"kind": "constant",
                                                                   "value": "0 m"},
                                 "initial_state": {"theta": f"{theta0} deg"}})
        peak = np.degrees(np.max(np.abs(run["plant.theta"].values)))
        assert peak >= theta0
        assert point.results[0].margin == pytest.approx(5.0 - peak, abs=1e-9)


def test_readme_python_example_runs_as_written(tmp_path, monkeypatch, capsys):
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    section = readme[readme.index("## Python API\n"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    assert len([ln for ln in code.splitlines() if ln.strip()]) <= 12
    (tmp_path / "requirements").symlink_to(ROOT / "requirements", target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    scope: dict = {}
    exec(compile(code, "README.md", "exec"), scope)
    # the margin the example printed, against the run's own samples in rpm
    speed_values = scope["run"]["plant.gearbox_speed_rpm"]
    assert speed_values.unit == "rpm"
    assert scope["speed"].margin == pytest.approx(110 - np.max(np.abs(speed_values.values)))
    assert re.match(r"gearbox \+\d+\.\d rpm, tilt \+\d\.\d\d deg", capsys.readouterr().out)
    assert (tmp_path / "reports" / "sine_tracking" / "junit.xml").is_file()
