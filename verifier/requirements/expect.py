"""Expected failures: ``expect: fail`` with a ``reason:`` on a requirement or on a whole file.

A shipped file may document a known deviation (the paper's 1 m sine falls on the real
actuator). Marking it keeps the evidence in every report while letting ``verify`` gate a
CI pipeline. The marking is strict, as pytest's ``xfail(strict=True)``: a marked item that
passes is reported as an *unexpected pass* and fails the exit code, so a fixed deviation
cannot stay marked unnoticed.

The unit of an expectation is what carries it:

- a **requirement**: expected to fail somewhere in the file, in the nominal run or at a
  sweep point. Its failing verdicts are *expected failures* (``xfail``), its passing ones
  stay passes; if it fails nowhere, its nominal verdict is an unexpected pass (``xpass``).
- a **file**: expected to fail as a whole. Every failure in it (requirements, sweep points,
  the capability search) is expected; if the file passes, that is an unexpected pass.

A log that does not match its scenario and a tool failure are never excused.

Verdicts: ``pass``, ``fail``, ``xfail`` (expected failure: does not fail the exit code),
``xpass`` (unexpected pass: fails it). :func:`classify` adds them to a ``results.json`` dict.
"""

from __future__ import annotations

PASS, FAIL, XFAIL, XPASS = "pass", "fail", "xfail", "xpass"
#: verdicts that do not fail the exit code
OK = (PASS, XFAIL)


def _case(passed: bool, reason: str | None) -> str:
    if passed:
        return PASS
    return XFAIL if reason else FAIL


def classify(res: dict, rf) -> dict:
    """Add verdicts to ``res`` (the results of ``rf``, a RequirementFile), in place.

    Per requirement result (nominal and sweep points): ``verdict`` and
    ``expected_failure`` (the reason, or None). Per file: ``expected_failure``, ``verdict``,
    ``ok`` (the verdict does not fail the exit code), ``unexpected_passes`` (one sentence
    each) and ``expected_failures`` (how many failing verdicts were expected).
    """
    file_reason = getattr(rf, "expect_fail", None)
    reasons = {r.id: getattr(r, "expect_fail", None) for r in rf.requirements}
    cases = [("nominal", r) for r in res["requirements"]]
    sweep = res.get("sweep")
    for p in (sweep["points"] if sweep else ()):
        cases += [("sweep", r) for r in p["requirements"]]
    failed_somewhere = {rid: False for rid in reasons}
    for _, r in cases:
        if not r["passed"]:
            failed_somewhere[r["id"]] = True
    unexpected: list[str] = []
    n_expected = 0
    for where, r in cases:
        reason = reasons.get(r["id"]) or file_reason
        r["expected_failure"] = reason
        r["verdict"] = _case(r["passed"], reason)
        n_expected += r["verdict"] == XFAIL
        own = reasons.get(r["id"])
        if own and where == "nominal" and not failed_somewhere[r["id"]]:
            r["verdict"] = XPASS
            unexpected.append(f"requirement '{r['id']}' is marked 'expect: fail' ({own}) but "
                              "passes in every run")
    s = res.get("search")
    if s:
        s["expected_failure"] = file_reason
        s["verdict"] = _case(s["passed"], file_reason)
        n_expected += s["verdict"] == XFAIL
    c = res.get("campaign")
    if c:   # the statistical verdict; an interrupted campaign is never excused
        c["expected_failure"] = file_reason
        c["classification"] = FAIL if not c["complete"] else \
            _case(c["verdict"] == "pass", file_reason)
        n_expected += c["classification"] == XFAIL
    raw_passed = bool(res["passed"])
    if file_reason and raw_passed:
        unexpected.append(f"the file is marked 'expect: fail' ({file_reason}) but every "
                          "requirement passes")
    excused = all(r["verdict"] in (PASS, XFAIL) for _, r in cases if r["verdict"] != XPASS) \
        and (not s or s["verdict"] in OK) and (not c or c["classification"] in OK)
    if res.get("metadata_issues") or not excused:
        verdict = FAIL
    elif unexpected:
        verdict = XPASS
    elif not raw_passed:
        verdict = XFAIL
    else:
        verdict = PASS
    res.update(expected_failure=file_reason, verdict=verdict, ok=verdict in OK,
               unexpected_passes=unexpected, expected_failures=n_expected)
    return res


def label(verdict: str) -> str:
    """How a verdict is written in the text reports."""
    return {PASS: "pass", FAIL: "FAIL", XFAIL: "expected failure",
            XPASS: "UNEXPECTED PASS"}.get(verdict, verdict)
