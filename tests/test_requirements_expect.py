"""Expected failures (``expect: fail`` + ``reason:``), strict as pytest's xfail(strict=True),
on the analytic stand-in plant of test_requirements_sweep_search (tilt decays as
theta0 e^{-t/0.4 s} below 33.3 deg, falls at 0.5 s above), so every verdict is known."""

import json

import pytest
from junitparser.xunit2 import JUnitXml

from test_requirements_sweep_search import stand_in  # noqa: F401  (fixture)
from verifier.cli import main

HEAD = """id: tilt
title: expected failures
scenario:
  duration: 4 s
  initial_state: {theta: THETA}
"""
UPRIGHT = """  - id: upright
    text: does not fall
    no_event: {signal: plant.fallen}
"""


def _bound(limit, mark=""):
    return f"""  - id: small-tilt
    text: the tilt stays below {limit}
{mark}    always: {{signal: plant.theta, abs: true, below: {limit}}}
"""


MARK = """    expect: fail
    reason: the initial tilt alone exceeds the bound
"""
FILE_MARK = "expect: fail\nreason: known to fall from this tilt\n"


def _verify(tmp_path, text, capsys):
    path = tmp_path / "tilt.yaml"
    path.write_text(text, encoding="utf-8")
    rc = main([str(path), "--out", str(tmp_path / "o"), "--jobs", "1"])
    out = capsys.readouterr()
    res = json.loads((tmp_path / "o" / "results.json").read_text()) \
        if (tmp_path / "o" / "results.json").is_file() else None
    return rc, res, out


def _cases(tmp_path):
    xml = JUnitXml.fromfile(str(tmp_path / "o" / "junit.xml"))
    return {c.name: c for suite in xml for c in suite}


def test_a_marked_requirement_that_fails_is_an_expected_failure(tmp_path, stand_in, capsys):
    # 10 deg initial tilt: |theta| <= 5 deg fails (margin -5 deg at t = 0), upright passes
    text = HEAD.replace("THETA", "10 deg") + "requirements:\n" + UPRIGHT + _bound("5 deg", MARK)
    rc, res, out = _verify(tmp_path, text, capsys)
    assert rc == 0, out.out
    assert res["passed"] is False and res["verdict"] == "xfail" and res["ok"] is True
    r = {x["id"]: x for x in res["requirements"]}
    assert r["small-tilt"]["verdict"] == "xfail" and r["upright"]["verdict"] == "pass"
    assert r["small-tilt"]["margin"] == pytest.approx(-5.0, abs=1e-9)
    assert "expected failure small-tilt" in out.out
    case = _cases(tmp_path)["small-tilt"]
    [skip] = case.result
    assert case.is_skipped and skip.type == "xfail"
    assert "the initial tilt alone exceeds the bound" in skip.message
    assert "FAIL (expected)" in (tmp_path / "o" / "report.md").read_text()


def test_a_marked_requirement_that_passes_fails_the_run(tmp_path, stand_in, capsys):
    text = HEAD.replace("THETA", "10 deg") + "requirements:\n" + UPRIGHT + _bound("20 deg", MARK)
    rc, res, out = _verify(tmp_path, text, capsys)
    assert rc == 1
    assert res["passed"] is True and res["verdict"] == "xpass" and res["ok"] is False
    assert "unexpected pass" in out.out and "XPASS" in out.out
    case = _cases(tmp_path)["small-tilt"]
    [fail] = case.result
    assert case.is_failure and fail.type == "UnexpectedPass"


def test_an_unmarked_failure_still_fails_beside_a_marked_one(tmp_path, stand_in, capsys):
    text = (HEAD.replace("THETA", "10 deg") + "requirements:\n" + _bound("5 deg", MARK)
            + _bound("6 deg").replace("small-tilt", "other"))
    rc, res, _ = _verify(tmp_path, text, capsys)
    assert rc == 1 and res["verdict"] == "fail"


def test_a_marked_file_that_fails_is_an_expected_failure(tmp_path, stand_in, capsys):
    # 40 deg: the stand-in falls at 0.5 s, every requirement fails
    text = (HEAD.replace("THETA", "40 deg") + FILE_MARK + "requirements:\n" + UPRIGHT
            + _bound("60 deg"))
    rc, res, out = _verify(tmp_path, text, capsys)
    assert rc == 0, out.out
    assert res["verdict"] == "xfail" and res["expected_failure"] == "known to fall from this tilt"
    assert all(r["verdict"] == "xfail" for r in res["requirements"])
    assert all(c.is_skipped for c in _cases(tmp_path).values())


def test_a_marked_file_that_passes_fails_the_run(tmp_path, stand_in, capsys):
    text = (HEAD.replace("THETA", "10 deg") + FILE_MARK + "requirements:\n" + UPRIGHT)
    rc, res, out = _verify(tmp_path, text, capsys)
    assert rc == 1 and res["verdict"] == "xpass"
    case = _cases(tmp_path)["expected failure of the file"]
    assert case.is_failure and case.result[0].type == "UnexpectedPass"


def test_a_sweep_point_failure_satisfies_a_marked_requirement(tmp_path, stand_in, capsys):
    # fails at the 10 deg point only: expected; the 0 deg point passes and stays a pass
    text = (HEAD.replace("THETA", "0 deg")
            + "sweep:\n  initial_state.theta: [0 deg, 10 deg]\nrequirements:\n"
            + _bound("5 deg", MARK))
    rc, res, out = _verify(tmp_path, text, capsys)
    assert rc == 0, out.out
    assert res["requirements"][0]["verdict"] == "pass"
    assert [p["requirements"][0]["verdict"] for p in res["sweep"]["points"]] == ["pass", "xfail"]


@pytest.mark.parametrize("mark, field, words", [
    ("    expect: fail\n", "requirements.0.expect", "needs a 'reason:'"),
    ("    reason: because\n", "requirements.0.reason", "without 'expect: fail'"),
    ("    expect: pass\n    reason: because\n", "requirements.0.expect", "not one of fail"),
])
def test_a_mark_needs_its_reason(tmp_path, stand_in, capsys, mark, field, words):
    text = HEAD.replace("THETA", "10 deg") + "requirements:\n" + _bound("5 deg", mark)
    path = tmp_path / "tilt.yaml"
    path.write_text(text, encoding="utf-8")
    assert main([str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: {path}:") and field in err and words in err, err
    assert "Traceback" not in err


def test_a_tool_failure_is_never_excused(tmp_path, monkeypatch, capsys):
    """A file marked expect: fail whose run ends in fmi2Error: exit 2 and a JUnit <error>."""
    from test_requirements_sweep_search import CATALOG, fake_simulate
    from verifier.log.data import Event
    from verifier.requirements import runs, single_run

    def erroring(rf, scenario, log_path, ssp=None):
        run = fake_simulate(rf, scenario, log_path, ssp)
        run.status = "error"
        run.events = [Event(1.0, "error", message="controller: fmi2Error")]
        return run

    monkeypatch.setattr(single_run, "simulate_scenario", erroring)
    monkeypatch.setattr(runs, "resolve_system", lambda rf: "stand-in.ssp")
    monkeypatch.setattr("verifier.requirements.signals.default_catalog",
                        lambda system=None: CATALOG)
    text = HEAD.replace("THETA", "40 deg") + FILE_MARK + "requirements:\n" + UPRIGHT
    rc, res, out = _verify(tmp_path, text, capsys)
    assert rc == 2 and "status error" in out.err
    case = _cases(tmp_path)["upright"]
    assert case.is_error and case.result[0].type == "ToolError"
