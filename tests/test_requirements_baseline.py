"""A requirement file's ``baseline:`` block: the nominal run compared with a baseline log,
each signal checked like a requirement, with its margin."""

import json
import shutil

import numpy as np
import pytest

import verifier
from verifier.cli import main
from verifier.log import read_log

SCENARIO = """scenario:
  duration: 0.6 s
  seed: 1
  setpoint: {kind: constant, value: 0 m}
  push: {time: PUSH, force: 2 N, duration: 0.1 s}
"""
HEAD = "id: base\ntitle: against the baseline\nsource: regression\n"
REQS = """requirements:
  - id: upright
    text: does not fall
    no_event: {signal: plant.fallen}
"""
BASELINE = """baseline:
  log: baseline.mcap
  signals: [plant.theta, plant.x_t]
  abs_tol: {plant.theta: 0.5 deg, plant.x_t: 2 mm}
"""


@pytest.fixture(scope="module")
def baseline(tmp_path_factory):
    d = tmp_path_factory.mktemp("base")
    verifier.simulate(SCENARIO.replace("PUSH", "0.2 s"), log=d / "baseline.mcap")
    return d / "baseline.mcap"


def _verify(tmp_path, baseline, push, extra=""):
    shutil.copy(baseline, tmp_path / "baseline.mcap")
    path = tmp_path / "base.yaml"
    path.write_text(HEAD + extra + SCENARIO.replace("PUSH", push) + BASELINE + REQS,
                    encoding="utf-8")
    rc = main([str(path), "--out", str(tmp_path / "o")])
    return rc, json.loads((tmp_path / "o" / "results.json").read_text())


def test_the_same_run_is_within_tolerance_by_the_whole_tolerance(tmp_path, baseline):
    rc, res = _verify(tmp_path, baseline, "0.2 s")
    assert rc == 0
    r = {x["id"]: x for x in res["requirements"]}
    assert set(r) == {"upright", "baseline-plant.theta", "baseline-plant.x_t"}
    assert r["baseline-plant.theta"]["unit"] == "deg"
    assert r["baseline-plant.theta"]["margin"] == pytest.approx(0.5, abs=1e-12)   # d = 0
    assert r["baseline-plant.x_t"]["margin"] == pytest.approx(2.0, abs=1e-12)     # mm


def test_a_different_run_fails_with_the_margin_of_its_largest_difference(tmp_path, baseline):
    rc, res = _verify(tmp_path, baseline, "0.25 s")
    run = read_log(tmp_path / "o" / "runs" / "nominal.mcap")["plant.theta"]
    base = read_log(baseline)["plant.theta"]
    d = np.degrees(np.abs(run.values - base.values))          # same grid, no time tolerance
    r = {x["id"]: x for x in res["requirements"]}["baseline-plant.theta"]
    assert r["margin"] == pytest.approx(0.5 - d.max(), rel=1e-9)
    assert r["worst_time"] == pytest.approx(base.t[np.argmax(d)])
    assert rc == 1 and not r["passed"] and d.max() > 0.5
    # the JUnit case carries it like any requirement
    assert "baseline-plant.theta" in (tmp_path / "o" / "junit.xml").read_text()


def test_an_expected_deviation_from_the_baseline(tmp_path, baseline):
    rc, res = _verify(tmp_path, baseline, "0.25 s",
                      extra="expect: fail\nreason: the push moved to 0.25 s\n")
    assert rc == 0 and res["verdict"] == "xfail"


@pytest.mark.parametrize("block, needle", [
    ("baseline:\n  log: nowhere.mcap\n", "baseline log not found"),
    ("baseline:\n  log: baseline.mcap\n  signals: [plant.tehta]\n", "did you mean 'plant.theta'"),
    ("baseline:\n  log: baseline.mcap\n  time_tol: 3 kg\n", "baseline.time_tol"),
])
def test_bad_baseline_blocks_are_one_line(tmp_path, baseline, capsys, block, needle):
    shutil.copy(baseline, tmp_path / "baseline.mcap")
    path = tmp_path / "b.yaml"
    path.write_text(HEAD + SCENARIO.replace("PUSH", "0.2 s") + block + REQS, encoding="utf-8")
    assert main([str(path)]) == 2
    err = capsys.readouterr().err
    assert needle in err and err.startswith(f"error: {path}:"), err
