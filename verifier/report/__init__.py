"""Verification reports: index.html, report.md, junit.xml and results.json per file."""

from __future__ import annotations

from pathlib import Path

from .html import combined_html, file_html, write_html
from .junit import write_junit
from .markdown import combined_markdown, file_markdown, write_markdown
from .results import file_results, tool_versions, write_json

__all__ = ["write_file_reports", "write_combined_reports", "file_results", "tool_versions"]


def write_file_reports(outcome, out_dir: str | Path, *, mode: str = "simulation",
                       log: str | None = None, log_sha256: str | None = None,
                       started: float | None = None) -> dict:
    """Write the four reports of one requirement file into ``out_dir``; return results.
    ``started``: POSIX time the verification of the file started (the reports' date)."""
    out = Path(out_dir)
    res = file_results(outcome, mode=mode, log=log, log_sha256=log_sha256, started=started)
    write_json(out / "results.json", res)
    write_markdown(out / "report.md", file_markdown(res))
    write_junit(out / "junit.xml", [res])
    write_html(out / "index.html", file_html(outcome, res))
    return res


def write_combined_reports(results: list[dict], out_dir: str | Path,
                           links: dict[str, str]) -> None:
    """Summary over several files (``verify requirements/``)."""
    out = Path(out_dir)
    write_json(out / "results.json", {"schema": "balance-verifier/summary/1",
                                      "passed": all(r["passed"] for r in results),
                                      "ok": all(r["ok"] for r in results),
                                      "files": results})
    md = combined_markdown(results) + "\n" + "\n".join(file_markdown(r, 2) for r in results)
    write_markdown(out / "report.md", md)
    write_junit(out / "junit.xml", results)
    write_html(out / "index.html", combined_html(results, links))
