"""Reading a results.json back for rendering (``verify report``): the JSON, the shape the
renderers read (a JSON Schema of the fields they use, other fields allowed), the agreement
of its verdicts with its requirements, and the figure files it names (:mod:`.figures`).

Every failure is an :class:`InputError` naming the file, the line and the field: a file
that is missing or not JSON, of another schema, with a field of the wrong type, with a
verdict its own requirements contradict (an edited file), or naming a figure that is
missing or not the one it records.
"""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
from jsonschema.exceptions import best_match

from ..errors import InputError
from .figures import load_figures
from .results import (PARTIAL_FALSIFICATION_SCHEMA, PASS, SCHEMA, SUMMARY_SCHEMA, VERDICTS,
                      XFAIL)

_NUM = {"type": "number"}
_NUM_OR_NULL = {"type": ["number", "null"]}
_INT = {"type": "integer"}
_STR = {"type": "string"}
_STR_OR_NULL = {"type": ["string", "null"]}
_BOOL = {"type": "boolean"}
_OBJ = {"type": "object"}
_OBJ_OR_NULL = {"type": ["object", "null"]}
_VERDICT = {"enum": list(VERDICTS)}
_SHA256 = {"type": "string", "pattern": "^[0-9a-f]{64}$"}


def _obj(required: dict, optional: dict | None = None, *, null: bool = False) -> dict:
    return {"type": ["object", "null"] if null else "object", "required": list(required),
            "properties": {**required, **(optional or {})}}


def _arr(items: dict) -> dict:
    return {"type": "array", "items": items}


_REQUIREMENT = _obj({"id": _STR, "text": _STR, "source": _STR_OR_NULL, "check": _STR,
                     "signal": _STR_OR_NULL, "passed": _BOOL, "margin": _NUM_OR_NULL,
                     "unit": _STR_OR_NULL, "worst_time": _NUM_OR_NULL, "message": _STR},
                    {"verdict": _VERDICT, "expected_failure": _STR_OR_NULL})
_SWEEP = _obj({"axes": _arr(_obj({"parameter": _STR, "unit": _STR_OR_NULL,
                                  "values": _arr(_STR)})),
               "passed": _BOOL,
               "points": _arr(_obj({"name": _STR, "values": _OBJ, "passed": _BOOL,
                                    "log": _STR_OR_NULL, "status": _STR,
                                    "requirements": _arr(_REQUIREMENT)}))}, null=True)
_SEARCH = _obj({"parameter": _STR, "unit": _STR, "minimum": _NUM, "resolution": _NUM,
                "found": _NUM_OR_NULL, "first_fail": _NUM_OR_NULL, "passed": _BOOL,
                "evaluations": _arr(_obj({"value": _NUM, "passed": _BOOL, "status": _STR,
                                          "margins": _OBJ, "failed": _arr(_STR),
                                          "log": _STR_OR_NULL}))},
               {"non_monotone": _BOOL, "verdict": _VERDICT}, null=True)
_INTERVAL = _obj({"estimate": _NUM_OR_NULL, "low": _NUM_OR_NULL, "high": _NUM_OR_NULL,
                  "confidence": _NUM})
_CAMPAIGN = _obj({"samples": _INT, "requested": _INT, "passed": _INT,
                  "pass_probability": _INTERVAL, "required": _NUM,
                  "verdict": {"enum": ["pass", "fail", "incomplete"]}, "complete": _BOOL,
                  "sampler": _STR, "vary": _arr(_obj({"parameter": _STR, "distribution": _STR})),
                  "requirements": _arr(_obj({"id": _STR, "samples": _INT, "passed": _INT,
                                             "pass_probability": _INTERVAL,
                                             "margin_percentiles": _OBJ_OR_NULL,
                                             "sensitivity": _arr(_OBJ), "worst": _arr(_OBJ)})),
                  "sensitivity": _arr(_OBJ), "worst": _arr(_OBJ),
                  "runs": _arr(_OBJ_OR_NULL)}, null=True)
_FIGURE = _obj({"file": _STR, "sha256": _SHA256}, null=True)
_FIGURES = _obj({"requirement": {"type": "object", "additionalProperties": _FIGURE},
                 "shown": {"type": "object", "additionalProperties": _FIGURE},
                 "sweep": _arr(_obj({"signal": _STR, "file": _STR_OR_NULL,
                                     "sha256": {"anyOf": [_SHA256, {"type": "null"}]}}))},
                {"omitted": _arr(_STR)})
_FILE = _obj({
    "schema": {"const": SCHEMA}, "file": _STR, "id": _STR, "title": _STR,
    "source": _STR_OR_NULL, "passed": _BOOL, "mode": _STR, "log": _STR_OR_NULL,
    "scenario": _obj({"duration_s": _NUM, "step_s": _NUM, "scheme": _STR, "seed": _INT}),
    "requirements": _arr(_REQUIREMENT), "metadata_issues": _arr(_STR),
    "run": _obj({"status": _STR, "end_time": _NUM_OR_NULL}),
    "summary": _obj({"requirements": _INT, "failed": _INT, "sweep_points": _INT,
                     "sweep_failed": _INT}),
    "tools": {"type": "object", "additionalProperties": _STR},
    "verdict": _VERDICT, "ok": _BOOL,
}, {"description": _STR_OR_NULL, "log_sha256": _STR_OR_NULL,
    "log_sha256_without_wallclock": _STR_OR_NULL, "complete": _BOOL, "sweep": _SWEEP,
    "search": _SEARCH, "campaign": _CAMPAIGN, "metadata": _OBJ_OR_NULL,
    "wallclock": _OBJ_OR_NULL, "log_tools": _OBJ_OR_NULL, "figures": _FIGURES,
    "expected_failure": _STR_OR_NULL, "unexpected_passes": _arr(_STR),
    "falsification": _OBJ})
#: the JSON Schema of each results.json schema name (the fields the renderers read)
SCHEMAS = {
    SCHEMA: _FILE,
    SUMMARY_SCHEMA: _obj({"schema": {"const": SUMMARY_SCHEMA}, "passed": _BOOL, "ok": _BOOL,
                          "files": _arr(_FILE)},
                         {"links": {"type": "object", "additionalProperties": _STR}}),
    PARTIAL_FALSIFICATION_SCHEMA: _obj({"schema": {"const": PARTIAL_FALSIFICATION_SCHEMA},
                                        "file": _STR, "id": _STR, "title": _STR,
                                        "complete": _BOOL, "falsification": _OBJ}),
}


def read_results(path: str | Path) -> tuple[dict, dict]:
    """``(results, figures)`` of the results.json ``path``: its object, checked, and the
    trace figures it names as base64 PNG (:func:`.figures.load_figures`)."""
    path = Path(path)
    name = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("no such results file", file=name) from None
    except IsADirectoryError:
        raise InputError("this is a folder, not a results file", file=name) from None
    except UnicodeDecodeError:
        raise InputError("not a results file: not UTF-8 text", file=name) from None
    try:
        res = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"not valid JSON: {exc.msg}", file=name, line=exc.lineno) from None
    lines = _Lines(text, name)
    kind = res.get("schema") if isinstance(res, dict) else None
    if not isinstance(kind, str) or kind not in SCHEMAS:
        raise InputError(f"not a results file of this tool: schema {kind!r} (expected one of "
                         f"{', '.join(SCHEMAS)})", file=name, line=lines("schema"),
                         field="schema")
    err = best_match(jsonschema.Draft202012Validator(SCHEMAS[kind]).iter_errors(res))
    if err is not None:
        field = ".".join(str(p) for p in err.absolute_path)
        raise InputError(err.message, file=name, line=lines(field), field=field or None)
    for where, r in [("", res)] if kind == SCHEMA else \
            [(f"files.{i}.", r) for i, r in enumerate(res.get("files") or [])]:
        problem = _contradiction(r)
        if problem:
            field, message = problem
            raise InputError(f"{message} (the file was edited?)", file=name,
                             line=lines(where + field), field=where + field)
    figures = load_figures(res.get("figures"), path.parent, name, lines) \
        if kind == SCHEMA else None
    return res, figures


def _contradiction(res: dict) -> tuple[str, str] | None:
    """A verdict of one file's results that its own requirements contradict, as
    ``(field, message)``, or None."""
    reqs = res["requirements"]
    failed = [r["id"] for r in reqs if not r["passed"]]
    n = res["summary"]["requirements"]
    if n != len(reqs):
        return "summary.requirements", f"says {n} requirements, the file lists {len(reqs)}"
    if res["summary"]["failed"] != len(failed):
        return ("summary.failed", f"says {res['summary']['failed']} failed, the requirements "
                f"say {len(failed)}")
    if res["passed"] and (failed or res["metadata_issues"]):
        why = f"requirement '{failed[0]}' failed" if failed else "the log does not match"
        return "passed", f"true, but {why}"
    if res["verdict"] == PASS and not res["passed"]:
        return "verdict", "'pass', but passed is false"
    if res["ok"] != (res["verdict"] in (PASS, XFAIL)):
        return "ok", f"{str(res['ok']).lower()}, but the verdict is '{res['verdict']}'"
    return None


class _Lines:
    """Line of a field (dotted path) in the results text, found only when an error needs
    it (JSON is YAML: the YAML loader records lines); None if it cannot be found."""

    def __init__(self, text: str, name: str):
        self._text, self._name, self._node = text, name, None

    def __call__(self, field: str) -> int | None:
        if self._node is None:
            from ..yamlfile import load_yaml_text   # only on the error path: a slow parse
            try:
                self._node = load_yaml_text(self._text, self._name)
            except InputError:
                return None
        return self._node.line(field)
