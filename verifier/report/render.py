"""The reports rendered from the results alone: report.md, junit.xml and index.html of one
file (a verification or a falsification), of several files, or of an interrupted
falsification, from the results.json object and the figures it names.

``verify FILE`` renders them from the results.json it has just written, read back, and
``verify report results.json`` from the same file: the same bytes in, the same bytes out.
"""

from __future__ import annotations

from pathlib import Path

from .falsification import falsification_html, falsification_markdown
from .html import combined_html, file_html, write_html
from .junit import write_junit
from .markdown import combined_markdown, file_markdown, write_markdown
from .results import PARTIAL_FALSIFICATION_SCHEMA, SUMMARY_SCHEMA
from .results_file import read_results

#: the reports rendered from results.json
RENDERED = ("report.md", "junit.xml", "index.html")


def render_file_reports(res: dict, figures: dict | None, out_dir: str | Path) -> None:
    """report.md, junit.xml and index.html of one file's results ``res`` (with its
    ``falsification`` section when it has one); ``figures``: its trace figures as base64
    PNG (:func:`verifier.report.figures.load_figures`)."""
    out = Path(out_dir)
    md, page = file_markdown(res), file_html(res, figures)
    f = res.get("falsification")
    if f:
        md += "\n" + falsification_markdown(f)
        page = page.replace("</body></html>", falsification_html(f) + "</body></html>", 1)
    write_markdown(out / "report.md", md)
    write_junit(out / "junit.xml", [res])
    write_html(out / "index.html", page)


def render_summary_reports(summary: dict, out_dir: str | Path) -> None:
    """The reports of several files (``verify requirements/``): the summary table, each
    file's section, a JUnit suite per file, and the page linking the files' pages."""
    out = Path(out_dir)
    files = summary["files"]
    md = combined_markdown(files) + "\n" + "\n".join(file_markdown(r, 2) for r in files)
    write_markdown(out / "report.md", md)
    write_junit(out / "junit.xml", files)
    write_html(out / "index.html", combined_html(files, summary.get("links") or {}))


def render_partial_falsification(res: dict, out_dir: str | Path) -> None:
    """report.md of an interrupted falsification (the trials that finished)."""
    write_markdown(Path(out_dir) / "report.md", f"# {res['title']}\n\n"
                   + falsification_markdown(res["falsification"]))


def render(res: dict, figures: dict | None, out_dir: str | Path) -> list[Path]:
    """Render the reports of results ``res`` (any results.json schema) into ``out_dir``;
    returns the files written."""
    out = Path(out_dir)
    if res["schema"] == SUMMARY_SCHEMA:
        render_summary_reports(res, out)
        names = RENDERED
    elif res["schema"] == PARTIAL_FALSIFICATION_SCHEMA:
        render_partial_falsification(res, out)
        names = ("report.md",)
    else:
        render_file_reports(res, figures, out)
        names = RENDERED
    return [out / n for n in names]


def render_results(path: str | Path, out_dir: str | Path | None = None) -> list[Path]:
    """Render the reports of the results.json ``path`` into ``out_dir`` (default: its
    folder); returns the files written. Bad, missing or altered input is an
    :class:`verifier.errors.InputError` naming the file, the line and the field."""
    res, figures = read_results(path)
    return render(res, figures, Path(out_dir) if out_dir is not None else Path(path).parent)
