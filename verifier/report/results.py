"""``results.json``: the machine-readable form of a verification, which the other reports
(and ``scripts/requirements_table.py``) are rendered from.

Wall-clock data (date, host, wall times) are only in its ``wallclock`` block, fixed when
``SOURCE_DATE_EPOCH`` is set, so the same inputs then give the same file. For the same reason
the log is identified by ``log_sha256_without_wallclock`` (:mod:`verifier.requirements.digest`);
the whole-file SHA-256 ``log_sha256`` is given only for a log passed with ``--log`` (an
input, the same on every rerun); of simulated logs it is in ``runs/SHA256SUMS``.
"""

from __future__ import annotations

import json
import platform
from importlib import metadata as importlib_metadata
from pathlib import Path

SCHEMA = "balance-verifier/results/1"
#: results.json of several files (``verify requirements/``)
SUMMARY_SCHEMA = "balance-verifier/summary/1"
#: results.json of an interrupted ``verify falsify`` (the trials that finished, no re-run)
PARTIAL_FALSIFICATION_SCHEMA = "balance-verifier/falsification/1"

#: the verdicts results.json holds (made by :func:`verifier.requirements.expect.classify`;
#: the renderers read them from the file, so they do not load the requirements package)
PASS, FAIL, XFAIL, XPASS = "pass", "fail", "xfail", "xpass"
VERDICTS = (PASS, FAIL, XFAIL, XPASS)

#: how the reports label ``log_sha256_without_wallclock``
#: (:func:`verifier.requirements.digest.log_content_sha256`)
CONTENT_LABEL = "SHA-256 of the log without its wall-clock record"

_TOOLS = ("balance-verifier", "numpy", "scipy", "fmpy", "mcap", "pint", "jsonschema",
          "matplotlib", "control", "dask", "distributed")


def tool_versions() -> dict[str, str]:
    """Versions of Python and of the tool and libraries the reports were made with."""
    out = {"python": platform.python_version()}
    for name in _TOOLS:
        try:
            out[name] = importlib_metadata.version(name)
        except importlib_metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def file_results(outcome, *, mode: str = "simulation", log: str | None = None,
                 log_sha256: str | None = None, started: float | None = None) -> dict:
    """results.json content of one requirement file (a FileOutcome).

    ``verdict`` / ``ok`` take expected failures into account (:mod:`..requirements.expect`);
    ``passed`` is the verdict of the checks alone. ``metadata`` is the deterministic run
    metadata, ``wallclock`` the date, host and wall times (:mod:`.runinfo`); ``started``:
    POSIX time the verification started."""
    from ..requirements.expect import classify
    from .runinfo import run_metadata, wallclock
    rf = outcome.rf
    nominal = outcome.nominal.to_dict()
    reqs = nominal["requirements"]
    sweep = None
    if rf.sweep:
        sweep = {"axes": [{"parameter": a.path, "unit": a.unit,
                           "values": [str(x) for x in a.texts]} for a in rf.sweep],
                 "passed": all(p.passed for p in outcome.sweep),
                 "points": [p.to_dict() for p in outcome.sweep]}
    search = outcome.search.to_dict() if outcome.search else None
    campaign = outcome.campaign.to_dict() if getattr(outcome, "campaign", None) else None
    n_fail = sum(not r["passed"] for r in reqs)
    res = {
        "schema": SCHEMA,
        "file": rf.path,
        "id": rf.id,
        "title": rf.title,
        "source": rf.source,
        "description": rf.description,
        "passed": bool(outcome.passed),
        "complete": bool(getattr(outcome, "complete", True)),
        "mode": mode,
        "log": log or outcome.nominal.log,
        "log_sha256_without_wallclock": outcome.nominal.log_digest,
        "log_sha256": log_sha256,
        "scenario": {"duration_s": rf.scenario.duration, "step_s": rf.scenario.step,
                     "scheme": rf.scenario.scheme, "seed": rf.scenario.seed},
        "requirements": reqs,
        "metadata_issues": outcome.nominal.metadata_issues,
        "run": {k: nominal[k] for k in ("status", "end_time", "events")},
        "sweep": sweep,
        "search": search,
        "campaign": campaign,
        "summary": {"requirements": len(reqs), "failed": n_fail,
                    "sweep_points": len(outcome.sweep),
                    "sweep_failed": sum(not p.passed for p in outcome.sweep),
                    "search_passed": None if search is None else search["passed"]},
        "tools": tool_versions(),
        "log_tools": outcome.nominal.log_versions or None,
        "metadata": run_metadata(outcome),
        "wallclock": wallclock(outcome, started),
    }
    return classify(res, rf)


def stopped_early_text(res: dict) -> str | None:
    """The sentence the reports give when search or campaign runs of ``res`` (a file's
    results) stopped early, once every verdict was decided (status ``decided``,
    :mod:`verifier.requirements.early_stop`); None when none did."""
    runs = [*((res.get("search") or {}).get("evaluations") or ()),
            *(r for r in ((res.get("campaign") or {}).get("runs") or ()) if r)]
    stopped = [r for r in runs if r.get("status") == "decided"]
    if not stopped:
        return None
    ends = [r["end_time"] for r in stopped if r.get("end_time") is not None]
    at = f" at t = {min(ends):.3f} s ... {max(ends):.3f} s" if ends else ""
    return (f"{len(stopped)} of the {len(runs)} search and campaign runs stopped early{at}: "
            "every verdict decided (status 'decided'; --early-stop).")


def write_json(path: str | Path, data: dict) -> Path:
    """Write ``data`` to ``path`` as results.json is written (2-space indent, no NaN)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2, sort_keys=False, allow_nan=False) + "\n",
                    encoding="utf-8")
    return path
