"""Sweeps and the parallel bisection search, with the simulator replaced by an analytic
response so that the true capability is known exactly.

Stand-in: from an initial tilt theta0 the tilt decays as theta0 e^{-t/0.4 s} when
theta0 < THRESHOLD, and the vehicle falls (fallen at t = 0.5 s, run stops) otherwise.
"""

import json
import math

import numpy as np
import pytest
from junitparser import JUnitXml

from verifier.log.data import Event, Signal
from verifier.master.result import RunResult
from verifier.requirements import load_requirement_file, runs, single_run
from verifier.requirements.runs import run_file
from verifier.requirements.signals import SignalCatalog, SignalInfo
from verifier.report import write_file_reports

THRESHOLD = math.radians(33.3)

REQ = """id: tilt
title: Recovery from an initial tilt (stand-in plant)
source: paper §VII, Fig 16
scenario:
  duration: 4 s
  initial_state: {theta: 10 deg}
sweep:
  initial_state.theta: {from: 0 deg, to: 30 deg, step: 10 deg}
search:
  parameter: initial_state.theta
  from: 0 deg
  to: 60 deg
  resolution: 0.5 deg
  minimum: 30 deg
requirements:
  - id: upright
    text: does not fall
    source: paper §VII
    no_event: {signal: plant.fallen}
  - id: settles
    text: tilt inside ±2 deg within 2 s
    source: paper §VII
    settles: {signal: plant.theta, target: 0 deg, band: 2 deg, within: 2 s}
"""

CATALOG = SignalCatalog({"plant.theta": SignalInfo("plant.theta", "rad"),
                         "plant.fallen": SignalInfo("plant.fallen", "", "Boolean")})


def fake_simulate(rf, scenario, log_path, ssp=None):
    theta0 = scenario.initial_state.get("theta", 0.0)
    h = scenario.step
    t = np.arange(scenario.n_steps + 1) * h
    events = []
    if theta0 >= THRESHOLD:
        t = t[t <= 0.5 + 1e-12]
        theta = theta0 + 2.0 * t ** 2
        events = [Event(0.5, "fallen")]
        status = "fallen"
    else:
        theta = theta0 * np.exp(-t / 0.4)
        status = "ok"
    fallen = np.zeros(len(t), dtype=bool)
    if events:
        fallen[-1] = True
    if log_path:
        with open(log_path, "w") as f:   # stands for the MCAP file
            f.write(f"theta0={theta0!r}\n")
    return stand_in_result(scenario, {"plant.theta": Signal(t, theta, "rad"),
                                      "plant.fallen": Signal(t, fallen, "", type="Boolean")},
                           status, events)


def stand_in_result(scenario, signals, status, events) -> RunResult:
    """What the master returns, for the stand-in's signals."""
    t = next(iter(signals.values())).t
    return RunResult(signals=signals, status=status, events=events, scheme="stand-in",
                     order=[], step=scenario.step, start=scenario.start,
                     end_time=float(t[-1]), steps=len(t) - 1)


@pytest.fixture
def stand_in(monkeypatch):
    """The stand-in replaces the closed loop of runs that the command line starts (a test
    that calls run_file gives it as ``simulator=``)."""
    monkeypatch.setattr(single_run, "simulate_scenario", fake_simulate)
    monkeypatch.setattr(runs, "resolve_system", lambda rf: "stand-in.ssp")
    monkeypatch.setattr("verifier.requirements.signals.default_catalog", lambda system=None: CATALOG)


class ReversedExecutor:
    """Stands in for the Dask executor (whose worker processes do not see the stand-in
    simulation patched into this one): items finish in reverse order, in batches of
    ``batch``, as they could on a cluster."""

    def __init__(self, batch=2):
        self.batch = batch

    def map(self, fn, items, progress=None):
        from verifier.executor import Mapped
        items = list(items)
        out = Mapped(results=[None] * len(items), done=[False] * len(items))
        starts = list(range(0, len(items), self.batch))[::-1]
        for s in starts:
            for i in range(s, min(s + self.batch, len(items))):
                out.results[i] = fn(items[i])
                out.done[i] = True
                out.finished += 1
                if progress:
                    progress(i, out.results[i])
        return out

    def close(self):
        pass


@pytest.mark.parametrize("executor", [None, ReversedExecutor(2)])
def test_search_brackets_the_true_capability(tmp_path, stand_in, executor):
    path = tmp_path / "tilt.yaml"
    path.write_text(REQ, encoding="utf-8")
    rf = load_requirement_file(path).bind(CATALOG)
    out = run_file(rf, tmp_path / "out", jobs=1, executor=executor, keep_logs="all",
                   simulator=fake_simulate)
    s = out.search
    found = math.radians(s.found)
    assert found < THRESHOLD <= math.radians(s.first_fail)
    assert math.radians(s.first_fail - s.found) <= math.radians(0.5) + 1e-12
    assert s.passed and not s.non_monotone
    # every run is logged
    assert all((tmp_path / "out" / "runs" / (e["log"].rpartition("/")[2])).exists()
               for e in s.evaluations)
    # sweep 0, 10, 20, 30 deg all recover; settling margin = 2 deg - theta0 e^{-2/0.4}
    assert [p.values["initial_state.theta"] for p in out.sweep] == ["0 deg", "10 deg",
                                                                    "20 deg", "30 deg"]
    for p, th in zip(out.sweep, (0, 10, 20, 30)):
        settle = next(r for r in p.results if r.id == "settles")
        assert settle.margin == pytest.approx(2 - th * math.exp(-5.0), abs=1e-9)
    assert out.passed


def test_search_is_independent_of_jobs(tmp_path, stand_in):
    """Same file, any batching and completion order: the same trial values and the same
    capability."""
    path = tmp_path / "tilt.yaml"
    path.write_text(REQ, encoding="utf-8")
    searches = []
    for k, ex in enumerate((None, ReversedExecutor(1), ReversedExecutor(3))):
        rf = load_requirement_file(path).bind(CATALOG)
        searches.append(run_file(rf, tmp_path / f"o{k}", jobs=1, executor=ex,
                                 simulator=fake_simulate).search)
    assert searches[0].found == searches[1].found == searches[2].found
    assert searches[0].first_fail == searches[1].first_fail == searches[2].first_fail
    trials = [[e["value"] for e in s.evaluations] for s in searches]
    assert trials[0] == trials[1] == trials[2]
    # and it is the true capability to within the resolution
    assert math.radians(searches[0].found) < THRESHOLD <= math.radians(searches[0].first_fail)


def test_failing_minimum_and_reports(tmp_path, stand_in):
    path = tmp_path / "tilt.yaml"
    path.write_text(REQ.replace("minimum: 30 deg", "minimum: 40 deg")
                    .replace("to: 30 deg, step: 10 deg", "to: 40 deg, step: 20 deg"),
                    encoding="utf-8")
    rf = load_requirement_file(path).bind(CATALOG)
    out = run_file(rf, tmp_path / "out", jobs=1, executor=ReversedExecutor(2),
                   simulator=fake_simulate)
    assert not out.search.passed and not out.passed
    write_file_reports(out, tmp_path / "out")
    xml = JUnitXml.fromfile(str(tmp_path / "out" / "junit.xml"))
    names = {c.name: c for suite in xml for c in suite}
    # 2 nominal + 2 x 3 sweep points + 1 search
    assert len(names) == 2 + 6 + 1
    bad = names["upright [initial_state.theta=40 deg]"]
    assert not bad.is_passed and "0.5000 s" in bad.result[0].message
    search_case = next(c for n, c in names.items() if n.startswith("search"))
    assert not search_case.is_passed
    data = json.loads((tmp_path / "out" / "results.json").read_text())
    assert data["summary"]["sweep_failed"] == 1 and data["search"]["passed"] is False
    html = (tmp_path / "out" / "index.html").read_text()
    assert "Capability search" in html and html.count("data:image/png;base64,") >= 4
    md = (tmp_path / "out" / "report.md").read_text()
    assert "Sweep" in md and "Capability search" in md


def test_input_error_in_a_worker_process_is_one_line_exit_2(tmp_path, monkeypatch, capsys):
    from verifier.cli import main
    from verifier.errors import InputError

    def failing(rf, scenario, log_path, ssp=None):
        if scenario.initial_state.get("theta", 0) > 0.3:
            raise InputError("the master refused this point", file=rf.path, line=7,
                             field="sweep")
        return fake_simulate(rf, scenario, log_path, ssp)

    monkeypatch.setattr(single_run, "simulate_scenario", failing)
    monkeypatch.setattr(runs, "resolve_system", lambda rf: "stand-in.ssp")
    monkeypatch.setattr("verifier.requirements.signals.default_catalog",
                        lambda system=None: CATALOG)
    path = tmp_path / "tilt.yaml"
    path.write_text(REQ, encoding="utf-8")
    assert main([str(path), "--out", str(tmp_path / "o"), "--jobs", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: {path}:7: sweep: the master refused this point"]


def test_an_fmu_error_in_a_run_is_a_tool_failure_exit_2(tmp_path, monkeypatch, capsys):
    from verifier.cli import main

    def erroring(rf, scenario, log_path, ssp=None):
        run = fake_simulate(rf, scenario, log_path, ssp)
        if scenario.initial_state.get("theta", 0) > 0.3:
            run.status = "error"
            run.events = [Event(1.0, "error", message="controller: fmi2Error")]
        return run

    monkeypatch.setattr(single_run, "simulate_scenario", erroring)
    monkeypatch.setattr(runs, "resolve_system", lambda rf: "stand-in.ssp")
    monkeypatch.setattr("verifier.requirements.signals.default_catalog",
                        lambda system=None: CATALOG)
    path = tmp_path / "tilt.yaml"
    path.write_text(REQ.replace("search:", "xsearch:").split("xsearch:")[0]
                    + REQ[REQ.index("requirements:"):], encoding="utf-8")
    assert main([str(path), "--out", str(tmp_path / "o"), "--jobs", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "status error" in err[0] and "fmi2Error" in err[0]
    assert (tmp_path / "o" / "junit.xml").is_file()     # the reports are still written
