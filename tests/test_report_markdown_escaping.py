"""report.md carries requirement text as text: raw HTML from a requirement file (a script,
a closing table cell, an entity) is escaped, checked by rendering the report with a real
CommonMark parser (markdown-it-py, raw HTML enabled as on GitHub job summaries minus its
sanitiser) and looking at the HTML it produces."""

from __future__ import annotations

from markdown_it import MarkdownIt

from verifier.cli import main

HOSTILE = "<script>alert(1)</script> </td><td>injected & more | pipe"

FILE = f"""id: hostile
title: "Title {HOSTILE}"
source: "src <b>bold</b>"
scenario:
  duration: 0.2 s
requirements:
  - id: up
    text: "{HOSTILE}"
    source: "<img src=x onerror=alert(2)>"
    no_event: {{signal: plant.fallen}}
"""


def test_report_md_escapes_raw_html(tmp_path, capsys):
    req = tmp_path / "hostile.yaml"
    req.write_text(FILE)
    rc = main([str(req), "--out", str(tmp_path / "out")])
    assert rc == 0, capsys.readouterr().err
    md = (tmp_path / "out" / "report.md").read_text()
    html = MarkdownIt("commonmark", {"html": True}).enable("table").render(md)
    for tag in ("<script", "<img", "<b>", "</td><td>injected"):
        assert tag not in html, tag
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in html
    assert "injected &amp; more" in html
    # the requirement row stays one row of six cells: the pipe did not split it
    body = html.split("<tbody>", 1)[1]
    row = next(line for line in body.split("<tr>") if "injected" in line)
    assert row.count("<td>") == 6

