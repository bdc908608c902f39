"""``junit.xml``: one test case per requirement, per requirement and sweep point, and per
capability search, so a CI system lists each verdict; a failure's message names the margin
(in the requirement's unit) and the time of the worst point."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path


def _failure_message(r: dict) -> str:
    margin = "no margin" if r["margin"] is None else f"margin {r['margin']:+.6g} {r['unit']}"
    at = "" if r["worst_time"] is None else f" at t = {r['worst_time']:.4f} s"
    return f"{r['id']} failed: {margin}{at}: {r['message']}"


def _case(suite, classname: str, name: str, r: dict | None, *, failed: bool = False,
          message: str = "", body: str = ""):
    case = ET.SubElement(suite, "testcase", classname=classname, name=name, time="0")
    if r is not None:
        failed = not r["passed"]
        message = _failure_message(r)
        body = f"{r['text']}\nsource: {r['source']}\n{r['message']}"
    if failed:
        fail = ET.SubElement(case, "failure", message=message, type="RequirementFailed")
        fail.text = body or message
    return failed


def junit_tree(files: list[dict]) -> ET.ElementTree:
    root = ET.Element("testsuites", name="verify")
    total = fails = 0
    for res in files:
        suite = ET.SubElement(root, "testsuite", name=res["id"], file=res["file"])
        n = f = 0
        cls = res["id"]
        if res.get("metadata_issues"):
            n += 1
            f += _case(suite, cls, "log matches scenario", None, failed=True,
                       message="; ".join(res["metadata_issues"]))
        for r in res["requirements"]:
            n += 1
            f += _case(suite, cls, r["id"], r)
        if res.get("sweep"):
            for p in res["sweep"]["points"]:
                point = ", ".join(f"{k}={v}" for k, v in p["values"].items())
                for r in p["requirements"]:
                    n += 1
                    f += _case(suite, cls, f"{r['id']} [{point}]", r)
        s = res.get("search")
        if s:
            n += 1
            found = "none passed" if s["found"] is None else f"{s['found']:.6g} {s['unit']}"
            msg = (f"search {s['parameter']}: largest passing value {found}, required at least "
                   f"{s['minimum']:.6g} {s['unit']}")
            f += _case(suite, cls, f"search {s['parameter']} >= {s['minimum']:g} {s['unit']}",
                       None, failed=not s["passed"], message=msg)
        suite.set("tests", str(n))
        suite.set("failures", str(f))
        suite.set("errors", "0")
        total += n
        fails += f
    root.set("tests", str(total))
    root.set("failures", str(fails))
    root.set("errors", "0")
    ET.indent(root)
    return ET.ElementTree(root)


def write_junit(path: str | Path, files: list[dict]) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    junit_tree(files).write(path, encoding="utf-8", xml_declaration=True)
    return path
