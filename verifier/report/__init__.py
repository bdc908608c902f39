"""Verification reports: index.html, report.md, junit.xml and results.json per file.

A verification writes results.json (:mod:`.results`) and the figures drawn from the runs'
signal traces (:mod:`.figures`), then renders the other three reports from those files
alone (:mod:`.render`), as ``verify report results.json`` does later.
"""

from __future__ import annotations

from pathlib import Path

from .figures import write_figures
from .render import render, render_results
from .results import (PARTIAL_FALSIFICATION_SCHEMA, SUMMARY_SCHEMA, file_results,
                      tool_versions, write_json)
from .results_file import read_results

__all__ = ["write_file_reports", "write_combined_reports", "write_falsification_reports",
           "write_partial_falsification", "render_results", "file_results", "tool_versions"]


def _write(res: dict, out: Path) -> dict:
    """results.json, then the reports rendered from it; returns the results as read back."""
    write_json(out / "results.json", res)
    back, figures = read_results(out / "results.json")
    render(back, figures, out)
    return back


def write_file_reports(outcome, out_dir: str | Path, *, mode: str = "simulation",
                       log: str | None = None, log_sha256: str | None = None,
                       started: float | None = None) -> dict:
    """Write the four reports of one requirement file into ``out_dir``; return results.
    ``started``: POSIX time the verification of the file started (the reports' date)."""
    out = Path(out_dir)
    res = file_results(outcome, mode=mode, log=log, log_sha256=log_sha256, started=started)
    res["figures"] = write_figures(outcome, out)
    return _write(res, out)


def write_combined_reports(results: list[dict], out_dir: str | Path,
                           links: dict[str, str]) -> None:
    """Summary over several files (``verify requirements/``); ``links``: file -> its page."""
    _write({"schema": SUMMARY_SCHEMA, "passed": all(r["passed"] for r in results),
            "ok": all(r["ok"] for r in results), "files": results, "links": links},
           Path(out_dir))


def write_falsification_reports(outcome, falsification: dict, out_dir: str | Path) -> dict:
    """The four reports of the re-run of the best point (``outcome``: a FileOutcome), with
    the ``falsification`` object added; returns the results."""
    out = Path(out_dir)
    res = file_results(outcome, mode="falsification")
    res["falsification"] = falsification
    res["figures"] = write_figures(outcome, out)
    return _write(res, out)


def write_partial_falsification(rf, falsification: dict, out_dir: str | Path) -> None:
    """After Ctrl-C: results.json and report.md with the trials that finished (no re-run)."""
    _write({"schema": PARTIAL_FALSIFICATION_SCHEMA, "file": rf.path, "id": rf.id,
            "title": rf.title, "complete": False, "falsification": falsification},
           Path(out_dir))
