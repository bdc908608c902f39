"""Early stop on the real closed loop: a run that is only evaluated stops once every verdict
is decided, says so, and reports what the full run reports (where it claims to); a run with
a pending requirement goes to its end; results do not depend on the number of workers.

The full run's truth is computed here from ``simulate()``'s own full-length signals with
plain NumPy (maxima, minima and a brute-force settling loop), not by the evaluation code."""

import json

import numpy as np
import pytest

from verifier.cli import main
from verifier.master import simulate
from verifier.master.status import RunStatus
from verifier.requirements.loader import requirement_file_from_text
from verifier.requirements.signals import catalog_for
from verifier.requirements.single_run import run_point

SCENARIO = """\
scenario:
  duration: 4 s
  step: 1 ms
  seed: 1
  initial_state: {theta: 10 deg}
  setpoint: {kind: constant, value: 0 m}
"""

#: every requirement decidable with a final margin: windows that end, an eventually
FINAL_REQS = """\
requirements:
  - id: upright-early
    text: does not fall in the first 1.5 s
    no_event: {signal: plant.fallen, until: 1.5 s}
  - id: speed-early
    text: gearbox output below 200 rpm during the first second
    always: {signal: plant.gearbox_speed_rpm, abs: true, below: 200 rpm, until: 1 s}
  - id: upright-tilt
    text: tilt never above 30 deg in the first 1.2 s
    never: {signal: plant.theta, above: 30 deg, until: 1.2 s}
  - id: tilt-back
    text: tilt inside 3 deg within 1 s, for 0.2 s
    eventually: {signal: plant.theta, target: 0 deg, band: 3 deg, within: 1 s, hold: 0.2 s}
"""

#: a violated bound whose margin (a minimum over time) is not final until the end
VIOLATED_REQS = """\
requirements:
  - id: upright-early
    text: does not fall in the first 1.5 s
    no_event: {signal: plant.fallen, until: 1.5 s}
  - id: speed-tight
    text: gearbox output below 5 rpm
    always: {signal: plant.gearbox_speed_rpm, abs: true, below: 5 rpm}
"""

PENDING_REQ = """\
  - id: tilt-bounded
    text: tilt never above 30 deg
    never: {signal: plant.theta, abs: true, above: 30 deg}
"""

HEAD = "id: es\ntitle: early stop\nsource: test\n"


def _file(reqs: str, extra: str = ""):
    rf = requirement_file_from_text(HEAD + SCENARIO + extra + reqs, "es.yaml")
    return rf.bind(catalog_for(rf))


def _run(rf, mode):
    return run_point(rf, "p", {}, None, keep_plots=False, early_stop=mode)


@pytest.fixture(scope="module")
def full():
    """The scenario run full length by the master itself, every signal kept."""
    rf = _file(FINAL_REQS)
    return simulate(rf.scenario).signals


@pytest.mark.parametrize("kernel", ["c", "python"])
def test_a_stop_request_ends_the_run_after_the_chunk_with_the_full_runs_points(full, kernel):
    """The master's side alone: an observer that asks to stop after its second chunk gets a
    run whose every signal is the full run's, point for point, up to the next chunk end."""
    from verifier.master.observers import StopWhenDecided
    calls = []

    def judge(signals, events, new):
        calls.append((new, len(signals["plant.theta"].t)))
        return len(calls) == 2

    watch = StopWhenDecided(["plant.theta", "no.such"], judge, reason="enough seen")
    run = simulate(_file(FINAL_REQS).scenario, observers=[watch], kernel=kernel)
    assert calls == [(0, 1024), (1024, 2048)]
    assert run.status == RunStatus.DECIDED and run.steps == 2048
    assert run.events[-1].message == "stopped early at t = 2.048 s: enough seen"
    assert set(run.signals) == set(full)
    for name, sig in run.signals.items():
        assert len(sig.t) == 2049
        assert np.array_equal(sig.t, full[name].t[:2049])
        assert np.array_equal(sig.values, full[name].values[:2049]), name


def _brute_eventually(t, theta_deg, *, band, within, hold):
    best = -np.inf
    for i in np.nonzero(t <= within + 1e-9)[0]:
        inside = (t >= t[i] - 1e-9) & (t <= t[i] + hold + 1e-9)
        best = max(best, float(np.min(band - np.abs(theta_deg[inside]))))
    return best


def test_final_mode_stops_early_with_the_full_runs_verdicts_and_margins(full):
    out = _run(_file(FINAL_REQS), "final")
    assert out.status == RunStatus.DECIDED
    # decisions fall on chunk ends (1024 steps): the last window ends at 1.5 s, the next
    # chunk end is 2.047 s, and the stopped run holds the point after it
    assert out.end_time == pytest.approx(2.048)
    event = out.events[-1]
    assert event.kind == "decided"
    assert event.message == "stopped early at t = 2.048 s: every verdict decided"
    t = full["plant.theta"].t
    theta = np.degrees(full["plant.theta"].values)
    speed = np.abs(full["plant.gearbox_speed_rpm"].values)
    res = {r.id: r for r in out.results}
    assert all(r.passed for r in out.results)
    assert not full["plant.fallen"].values[t <= 1.5].any()
    first = t <= 1.0 + 1e-9
    assert res["speed-early"].margin == 200.0 - speed[first].max()
    assert res["speed-early"].worst_time == t[first][np.argmax(speed[first])]
    early = t <= 1.2 + 1e-9
    assert res["upright-tilt"].margin == pytest.approx(30.0 - theta[early].max(), abs=1e-9)
    assert res["tilt-back"].margin == pytest.approx(
        _brute_eventually(t, theta, band=3.0, within=1.0, hold=0.2), abs=1e-9)
    assert all("stopped early at t = 2.0480 s: every verdict decided" in r.message
               for r in out.results)
    # and the full run, evaluated with early stop off, agrees number for number
    whole = _run(_file(FINAL_REQS), "off")
    assert whole.status == RunStatus.COMPLETED and whole.end_time == 4.0
    for r in whole.results:
        assert (r.passed, r.margin, r.worst_time) == \
            (res[r.id].passed, res[r.id].margin, res[r.id].worst_time)


def test_verdicts_mode_stops_on_a_violation_with_the_margin_of_what_it_measured(full):
    rf = _file(VIOLATED_REQS)
    out = _run(rf, "verdicts")
    assert out.status == RunStatus.DECIDED and out.end_time == pytest.approx(2.048)
    t = full["plant.theta"].t
    speed = np.abs(full["plant.gearbox_speed_rpm"].values)
    res = {r.id: r for r in out.results}
    tight = res["speed-tight"]
    assert not tight.passed and speed.max() > 5.0
    # the margin measured on the data up to the stop; the full run's is at most this
    seen = t <= 2.048 + 1e-9
    assert tight.margin == 5.0 - speed[seen].max()
    assert tight.margin >= 5.0 - speed.max()
    assert "the full run's margin is at most this" in tight.message
    assert res["upright-early"].passed
    # the default (final) does not stop on a margin that is not final: full length
    default = _run(rf, "final")
    assert default.status == RunStatus.COMPLETED and default.end_time == 4.0
    assert {r.id: r.margin for r in default.results}["speed-tight"] == 5.0 - speed.max()


def test_a_pending_requirement_keeps_the_run_going():
    out = _run(_file(VIOLATED_REQS + PENDING_REQ), "verdicts")
    assert out.status == RunStatus.COMPLETED and out.end_time == 4.0
    assert not any(e.kind == "decided" for e in out.events)
    assert not any("stopped early" in r.message for r in out.results)


def test_a_run_with_a_log_or_traces_is_not_stopped(tmp_path):
    rf = _file(FINAL_REQS)
    logged = run_point(rf, "p", {}, str(tmp_path / "p.mcap"), keep_plots=False,
                       early_stop="verdicts")
    traced = run_point(rf, "p", {}, None, keep_plots=False, early_stop="verdicts",
                       traces=("plant.theta",))
    assert logged.status == traced.status == RunStatus.COMPLETED
    assert logged.end_time == traced.end_time == 4.0


SEARCH = """\
search:
  parameter: initial_state.theta
  from: 5 deg
  to: 20 deg
  resolution: 5 deg
  minimum: 10 deg
"""


@pytest.mark.slow
def test_results_do_not_depend_on_the_number_of_workers(tmp_path, monkeypatch):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    path = tmp_path / "es.yaml"
    path.write_text(HEAD + SCENARIO + SEARCH + VIOLATED_REQS)
    out = tmp_path / "out"
    results = {}
    for jobs in ("1", "2"):
        assert main([str(path), "--out", str(out), "--keep-logs", "none", "--early-stop",
                     "verdicts", "--jobs", jobs]) == 1
        results[jobs] = (out / "results.json").read_bytes()
    assert results["1"] == results["2"]
    evaluations = json.loads(results["1"])["search"]["evaluations"]
    assert evaluations and all(e["status"] == "decided" for e in evaluations)
    assert all(e["end_time"] == pytest.approx(2.048) for e in evaluations)
    # and the reports say so
    said = (f"{len(evaluations)} of the {len(evaluations)} search and campaign runs stopped "
            "early at t = 2.048 s ... 2.048 s: every verdict decided")
    assert said in (out / "report.md").read_text()
    assert said in (out / "index.html").read_text()


def test_a_run_that_falls_reports_what_the_recorded_run_reports():
    # only evaluated, the run records nothing but the requirements' signals (record=False):
    # a run that ends when the robot falls must report the end, verdicts and margins of the
    # same run with every signal recorded (early stop off)
    text = HEAD + SCENARIO.replace("theta: 10 deg", "theta: 40 deg") + VIOLATED_REQS
    rf = requirement_file_from_text(text, "fall.yaml")
    rf = rf.bind(catalog_for(rf))
    watched, recorded = _run(rf, "final"), _run(rf, "off")
    full = simulate(rf.scenario).signals
    assert full["plant.fallen"].values.any()          # it does fall
    assert watched.status == recorded.status
    assert watched.end_time == recorded.end_time == float(full["plant.theta"].t[-1])
    assert [(r.id, r.passed, r.margin, r.worst_time, r.message) for r in watched.results] == \
        [(r.id, r.passed, r.margin, r.worst_time, r.message) for r in recorded.results]
