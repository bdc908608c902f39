"""Report figures: sweep overlays take the check's transform (|signal| with abs: true) and
draw its thresholds; the search and sweep charts plot each requirement's margin against
the value; a requirement's show: signals get their own figure."""

import json
from types import SimpleNamespace

import numpy as np
import pytest

from verifier.cli import main
from verifier.report import plots
from verifier.requirements import requirement_file_from_text
from verifier.requirements.signals import SignalCatalog, SignalInfo

REQ = """id: p
title: plots
scenario:
  duration: 1 s
  setpoint: {kind: constant, value: 0 m}
requirements:
  - id: speed
    text: gearbox below 110 rpm
    always: {signal: plant.gearbox_speed_rpm, abs: true, below: 110 rpm}
"""


@pytest.fixture
def figures(monkeypatch):
    """plots return their matplotlib figure instead of a PNG."""
    monkeypatch.setattr(plots, "_png", lambda fig: fig)


def test_sweep_overlay_uses_the_checks_transform_and_threshold(figures):
    rf = requirement_file_from_text(REQ).bind(SignalCatalog(
        {"plant.gearbox_speed_rpm": SignalInfo("plant.gearbox_speed_rpm", "rpm")}))
    t = np.linspace(0, 1, 101)
    points = [SimpleNamespace(values={"push.force": f"{k} N"}, passed=True,
                              traces={"plant.gearbox_speed_rpm": (t, -k * 30 * np.sin(6 * t),
                                                                  "rpm")}) for k in (1, 2)]
    fig = plots.sweep_figure(points, "plant.gearbox_speed_rpm", rf.requirements[0])
    ax = fig.axes[0]
    curves = [ln for ln in ax.lines if len(ln.get_xdata()) == len(t)]
    for ln, k in zip(curves, (1, 2)):
        assert np.allclose(ln.get_ydata(), np.abs(k * 30 * np.sin(6 * t)))     # |signal|
    flat = [ln for ln in ax.lines if len(set(np.ravel(ln.get_ydata()))) == 1]
    assert [float(ln.get_ydata()[0]) for ln in flat] == pytest.approx([110.0])   # rpm
    assert ax.get_ylabel() == "|plant.gearbox_speed_rpm| [rpm]"


def test_search_chart_is_margin_against_value(figures):
    search = {"parameter": "push.force", "unit": "N", "minimum": 4.0, "found": 5.0,
              "evaluations": [{"value": v, "passed": m > 0, "margins": {"speed": m}}
                              for v, m in ((0.0, 60.0), (5.0, 2.0), (10.0, -30.0))]}
    fig = plots.search_figure(search, {"speed": "rpm"})
    ax = fig.axes[0]
    xs = np.concatenate([ln.get_xdata() for ln in ax.lines if ln.get_marker() == "o"])
    ys = np.concatenate([ln.get_ydata() for ln in ax.lines if ln.get_marker() == "o"])
    assert sorted(zip(xs, ys)) == [(0.0, 60.0), (5.0, 2.0), (10.0, -30.0)]
    assert "[rpm]" in ax.get_ylabel()


def test_show_signals_are_plotted_with_the_requirement(tmp_path):
    text = REQ.replace("    always:", "    show: [controller.torque_cmd, plant.theta]\n    always:")
    path = tmp_path / "p.yaml"
    path.write_text(text + "sweep:\n  initial_state.theta: [1 deg, 2 deg]\n", encoding="utf-8")
    assert main([str(path), "--out", str(tmp_path / "o")]) == 0
    html = (tmp_path / "o" / "index.html").read_text()
    assert 'alt="speed signals"' in html and 'alt="margin against the swept value"' in html
    bad = tmp_path / "bad.yaml"
    bad.write_text(REQ.replace("    always:", "    show: [controller.torqe_cmd]\n    always:"),
                   encoding="utf-8")
    assert main([str(bad)]) == 2


def test_results_unchanged_by_show(tmp_path):
    """show: is presentation only: verdicts and margins are those without it."""
    for name, text in (("a", REQ), ("b", REQ.replace("    always:",
                                                      "    show: [plant.theta]\n    always:"))):
        (tmp_path / f"{name}.yaml").write_text(text.replace("id: p", f"id: {name}"))
        assert main([str(tmp_path / f"{name}.yaml"), "--out", str(tmp_path / name)]) == 0
    a, b = (json.loads((tmp_path / n / "results.json").read_text())["requirements"]
            for n in ("a", "b"))
    assert a == b
