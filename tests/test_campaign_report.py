"""The reports of a campaign on the real closed loop (issue 9, item 4), run with --samples N
instead of the file's count: JUnit carries the statistics as test-case properties, equal to
counts recomputed here from the runs of results.json (the interval's lower bound solves the
exact binomial tail); the Markdown report's log links name kept files; the HTML report has,
per requirement with a margin, a histogram and the margin against the most sensitive value;
the histogram draws the threshold at margin 0."""

import json
import math
import re

import pytest
from junitparser import xunit2

from verifier.cli import main
from verifier.report import campaign as campaign_report

CAMPAIGN = """\
id: report_campaign
title: Campaign with falls among the samples
source: test
scenario:
  duration: 1.5 s
  step: 1 ms
  seed: 1
  setpoint: {kind: constant, value: 0 m}
  push: {time: 0.3 s, force: 2 N, duration: 0.1 s}
campaign:
  samples: 64
  sampler: sobol
  seed: 5
  vary:
    push.force: {uniform: {low: 0.5 N, high: 9 N}}
    vehicle.chassis.mass: {normal: {std: 5 %}}
  pass_probability: 0.5
  confidence: 0.9
requirements:
  - id: upright
    text: The vehicle does not fall.
    no_event: {signal: plant.fallen}
  - id: wheel-speed
    text: The gearbox output stays below 110 rpm.
    always: {signal: plant.gearbox_speed_rpm, abs: true, below: 110 rpm}
"""


def _tail_ge(k, n, p):   # P(X >= k), X ~ Binomial(n, p): the exact lower bound's equation
    return sum(math.comb(n, j) * p ** j * (1 - p) ** (n - j) for j in range(k, n + 1))


def test_campaign_reports_carry_the_statistics_of_the_runs(tmp_path, monkeypatch):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    path = tmp_path / "campaign.yaml"
    path.write_text(CAMPAIGN)
    out = tmp_path / "out"
    # --samples overrides the file's 64
    main([str(path), "--out", str(out), "--jobs", "1", "--keep-logs", "all", "--samples", "8"])
    c = json.loads((out / "results.json").read_text())["campaign"]
    runs = [r for r in c["runs"] if r is not None]
    passed = sum(r["passed"] for r in runs)
    assert len(runs) == 8 and 0 < passed < 8      # the push range has falls and recoveries
    assert c["passed"] == passed and c["samples"] == c["requested"] == 8
    # JUnit: the campaign case and one per requirement, statistics as properties
    cases = {case.name: case for suite in xunit2.JUnitXml.fromfile(str(out / "junit.xml"))
             for case in suite}
    props = {p.name: p.value for p in cases["campaign"].properties()}
    assert int(props["samples"]) == 8 and int(props["passed"]) == passed
    low = float(props["low"])
    assert _tail_ge(passed, 8, low) == pytest.approx(0.05, rel=1e-6)
    ws_passed = sum(1 for r in runs if "wheel-speed" not in r["failed"])
    ws = {p.name: p.value for p in cases["campaign wheel-speed"].properties()}
    assert int(ws["passed"]) == ws_passed
    margins = [r["margins"]["wheel-speed"] for r in runs]
    assert None not in margins                    # a fall too has a wheel-speed margin
    assert float(ws["margin_min"]) == min(margins)
    # Markdown: every log link names a kept file
    md = (out / "report.md").read_text()
    links = re.findall(r"\]\((runs/[^)]+\.mcap)\)", md)
    assert links and all((out / link).is_file() for link in links)
    # HTML: histogram and margin-against-parameter figures of the margin requirement
    page = (out / "index.html").read_text()
    assert 'alt="wheel-speed margins"' in page
    assert re.search(r'alt="wheel-speed against [^"]+"', page)


def test_histogram_draws_the_threshold_at_zero(monkeypatch):
    drawn = {}
    monkeypatch.setattr(campaign_report.plots, "_png", lambda fig: drawn.setdefault("fig", fig)
                        and "png")
    assert campaign_report.histogram_figure([1.0, -0.5, None, 2.0], "r", "cm") == "png"
    ax = drawn["fig"].axes[0]
    zero = [ln for ln in ax.lines if list(ln.get_xdata()) == [0.0, 0.0]]
    assert len(zero) == 1
    assert sum(p.get_height() for p in ax.patches) == 3      # the run without a margin is not
    assert "1 runs without a margin" in ax.get_title()
