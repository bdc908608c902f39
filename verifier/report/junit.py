"""``junit.xml`` for CI systems (Jenkins, GitLab, GitHub Actions report actions).

One test case per requirement, per requirement and sweep point, and per capability search,
so a CI system lists each verdict. Each case carries ``time`` (the wall time of the run it
was judged on, in seconds; of a search, the sum of its runs) and ``<properties>``: the
requirement id, its source, check and signal, the margin with its unit, the time of the
worst point, the log path and the verdict. A failed requirement is a ``<failure>`` whose
message names the margin and the worst time; a run that the tool could not complete (an FMU
returned fmi2Error or fmi2Fatal) is an ``<error>``, not a verdict on the controller; an
expected failure (``expect: fail``) is ``<skipped type="xfail">`` as pytest writes it, and an
unexpected pass of a marked item a ``<failure type="UnexpectedPass">``.

Each suite has ``time`` (the wall time of all its runs: the requirement cases of one run
share it), ``timestamp`` (ISO 8601, UTC, as Ant writes it: no zone) and ``hostname``
from the run's :mod:`wall-clock record <verifier.report.runinfo>`; with ``SOURCE_DATE_EPOCH``
set those and the times are fixed, so the file is byte-identical between reruns.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from .campaign import campaign_junit
from .results import XFAIL, XPASS

#: run statuses that are tool failures (an <error>, not a <failure>)
_TOOL_FAILURES = ("error", "fatal")


def _failure_message(r: dict) -> str:
    margin = "no margin" if r["margin"] is None else f"margin {r['margin']:+.6g} {r['unit']}"
    at = "" if r["worst_time"] is None else f" at t = {r['worst_time']:.4f} s"
    return f"{r['id']} failed: {margin}{at}: {r['message']}"


def _seconds(x) -> str:
    return f"{float(x or 0.0):.3f}"


def _properties(parent, props: dict) -> None:
    items = [(k, v) for k, v in props.items() if v is not None and v != ""]
    if not items:
        return
    el = ET.SubElement(parent, "properties")
    for k, v in items:
        ET.SubElement(el, "property", name=k, value=str(v))


class _Counts:
    def __init__(self):
        self.tests = self.failures = self.errors = self.skipped = 0
        self.time = 0.0

    def add(self, other: "_Counts"):
        for k in ("tests", "failures", "errors", "skipped", "time"):
            setattr(self, k, getattr(self, k) + getattr(other, k))

    def put(self, el):
        el.set("tests", str(self.tests))
        el.set("failures", str(self.failures))
        el.set("errors", str(self.errors))
        el.set("skipped", str(self.skipped))
        el.set("time", _seconds(self.time))


def _case(suite, counts: _Counts, classname: str, name: str, *, time: float,
          props: dict, kind: str | None = None, message: str = "", body: str = "",
          err_type: str = ""):
    """kind: None (pass), 'failure', 'error' or 'skipped'."""
    case = ET.SubElement(suite, "testcase", classname=classname, name=name,
                         time=_seconds(time))
    _properties(case, props)
    counts.tests += 1
    if kind is not None:
        el = ET.SubElement(case, kind, message=message, type=err_type)
        if body:
            el.text = body
        if kind == "failure":
            counts.failures += 1
        elif kind == "error":
            counts.errors += 1
        else:
            counts.skipped += 1
    return case


def _requirement_case(suite, counts, cls, name, r: dict, *, status: str, time, log,
                      extra: dict | None = None):
    verdict = r.get("verdict", "pass" if r["passed"] else "fail")
    props = {"requirement": r["id"], "source": r["source"], "check": r["check"],
             "signal": r["signal"], "margin": None if r["margin"] is None else
             f"{r['margin']:.6g}", "unit": r["unit"],
             "worst_time": None if r["worst_time"] is None else f"{r['worst_time']:.6g}",
             "log": log, "verdict": verdict, "expected_failure": r.get("expected_failure"),
             **(extra or {})}
    body = f"{r['text']}\nsource: {r['source']}\n{r['message']}"
    if status in _TOOL_FAILURES and not r["passed"]:
        return _case(suite, counts, cls, name, time=time, props=props, kind="error",
                     message=f"the run stopped with status {status}: {r['message']}",
                     body=body, err_type="ToolError")
    if verdict == XFAIL:
        return _case(suite, counts, cls, name, time=time, props=props, kind="skipped",
                     message=f"expected failure: {r['expected_failure']}: "
                     f"{_failure_message(r)}", err_type="xfail")
    if verdict == XPASS:
        return _case(suite, counts, cls, name, time=time, props=props, kind="failure",
                     message=f"unexpected pass (marked 'expect: fail': "
                     f"{r['expected_failure']})", body=body, err_type="UnexpectedPass")
    if not r["passed"]:
        return _case(suite, counts, cls, name, time=time, props=props, kind="failure",
                     message=_failure_message(r), body=body, err_type="RequirementFailed")
    return _case(suite, counts, cls, name, time=time, props=props)


def _suite(root, res: dict) -> _Counts:
    run = res.get("wallclock") or {}
    attrs = {"name": res["id"]}
    if run.get("timestamp"):
        attrs["timestamp"] = run["timestamp"]
    if run.get("hostname"):
        attrs["hostname"] = run["hostname"]
    suite = ET.SubElement(root, "testsuite", **attrs, file=res["file"])
    counts = _Counts()
    meta = res.get("metadata") or {}
    _properties(suite, {"file": res["file"], "title": res["title"], "source": res["source"],
                        "verdict": res.get("verdict"),
                        "expected_failure": res.get("expected_failure"),
                        "tool_version": meta.get("tool_version"),
                        "git_commit": meta.get("git_commit")})
    cls = res["id"]
    times = run.get("runs") or {}
    nominal = res.get("run") or {}
    if res.get("metadata_issues"):
        _case(suite, counts, cls, "log matches scenario", time=0.0,
              props={"log": res.get("log")}, kind="failure",
              message="; ".join(res["metadata_issues"]), err_type="LogMismatch")
    for r in res["requirements"]:
        _requirement_case(suite, counts, cls, r["id"], r, status=nominal.get("status", ""),
                          time=times.get("nominal", 0.0), log=res.get("log"))
    if res.get("sweep"):
        for p in res["sweep"]["points"]:
            point = ", ".join(f"{k}={v}" for k, v in p["values"].items())
            for r in p["requirements"]:
                _requirement_case(suite, counts, cls, f"{r['id']} [{point}]", r,
                                  status=p.get("status", ""), time=times.get(p["name"], 0.0),
                                  log=p.get("log"), extra={"point": point})
    s = res.get("search")
    if s:
        found = "none passed" if s["found"] is None else f"{s['found']:.6g} {s['unit']}"
        msg = (f"search {s['parameter']}: largest passing value {found}, required at least "
               f"{s['minimum']:.6g} {s['unit']}")
        props = {"parameter": s["parameter"], "found": None if s["found"] is None else
                 f"{s['found']:.6g}", "minimum": f"{s['minimum']:.6g}", "unit": s["unit"],
                 "source": s.get("source"), "verdict": s.get("verdict"),
                 "expected_failure": s.get("expected_failure"),
                 "runs": str(len(s["evaluations"]))}
        t = run.get("search") or 0.0
        name = f"search {s['parameter']} >= {s['minimum']:g} {s['unit']}"
        tool = [e for e in s["evaluations"] if e["status"] in _TOOL_FAILURES]
        verdict = s.get("verdict", "pass" if s["passed"] else "fail")
        if tool:
            _case(suite, counts, cls, name, time=t, props=props, kind="error",
                  message=f"{len(tool)} search runs stopped with status {tool[0]['status']}",
                  err_type="ToolError")
        elif verdict == XFAIL:
            _case(suite, counts, cls, name, time=t, props=props, kind="skipped",
                  message=f"expected failure: {s['expected_failure']}: {msg}", err_type="xfail")
        elif not s["passed"]:
            _case(suite, counts, cls, name, time=t, props=props, kind="failure", message=msg,
                  err_type="CapabilityBelowMinimum")
        else:
            _case(suite, counts, cls, name, time=t, props=props)
    if res.get("campaign"):
        campaign_junit(suite, counts, cls, res["campaign"], time=run.get("campaign") or 0.0)
    for text in res.get("unexpected_passes") or ():
        if text.startswith("the file "):   # a requirement's is on its own case
            _case(suite, counts, cls, "expected failure of the file", time=0.0,
                  props={"verdict": XPASS, "expected_failure": res.get("expected_failure")},
                  kind="failure", message=f"unexpected pass: {text}", err_type="UnexpectedPass")
    # the suite took the wall time of its runs (several cases share one run)
    counts.time = float(sum(times.values())) + float(run.get("search") or 0.0)
    counts.put(suite)
    return counts


def junit_tree(files: list[dict]) -> ET.ElementTree:
    """The JUnit XML of the results of ``files`` (one suite each)."""
    root = ET.Element("testsuites", name="verify")
    total = _Counts()
    for res in files:
        total.add(_suite(root, res))
    total.put(root)
    stamps = sorted((r.get("wallclock") or {}).get("timestamp") or "" for r in files)
    if stamps and stamps[0]:
        root.set("timestamp", stamps[0])
    ET.indent(root)
    return ET.ElementTree(root)


def write_junit(path: str | Path, files: list[dict]) -> Path:
    """Write the JUnit XML of ``files``' results to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    junit_tree(files).write(path, encoding="utf-8", xml_declaration=True)
    return path
