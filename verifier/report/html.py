"""``index.html``: a self-contained page (inline CSS, figures as base64 PNG) per file,
rendered from the file's results (results.json) and its trace figures
(:mod:`verifier.report.figures`) alone."""

from __future__ import annotations

import html
from pathlib import Path

from . import plots
from .campaign import campaign_html
from .results import CONTENT_LABEL, stopped_early_text

_CSS = """
body{font-family:system-ui,sans-serif;margin:2em;max-width:1100px;color:#222}
h1{font-size:1.5em}h2{font-size:1.2em;margin-top:1.6em}
table{border-collapse:collapse;margin:.6em 0}td,th{border:1px solid #ccc;padding:.25em .6em;
font-size:.9em;vertical-align:top}th{background:#f3f3f3}
.pass{color:#17702c;font-weight:600}.fail{color:#b3261e;font-weight:700}
.xfail{color:#8a5a00;font-weight:600}
.req{border:1px solid #ddd;padding:.6em 1em;margin:1em 0;border-radius:4px}
code{background:#f5f5f5;padding:0 .2em}img{max-width:100%}.small{color:#666;font-size:.85em}
"""


def _e(x) -> str:
    return html.escape(str(x))


def _verdict(ok) -> str:
    """``ok``: a bool (the check's verdict) or a verdict of :mod:`..requirements.expect`."""
    if ok is True or ok == "pass":
        return '<span class="pass">PASS</span>'
    if ok == "xfail":
        return '<span class="xfail">EXPECTED FAILURE</span>'
    if ok == "xpass":
        return '<span class="fail">UNEXPECTED PASS</span>'
    return '<span class="fail">FAIL</span>'


def _v(r) -> str:
    """The verdict of a results dict (expected failures included)."""
    return _verdict(r.get("verdict") or r["passed"])


def _margin(r: dict) -> str:
    return "—" if r["margin"] is None else f"{r['margin']:+.4g} {_e(r['unit'])}"


def _img(b64: str | None, alt: str) -> str:
    if not b64:
        return ""
    return f'<img alt="{_e(alt)}" src="data:image/png;base64,{b64}">'


def file_html(res: dict, figures: dict | None = None) -> str:
    """The page of one requirement file from its results (``res``, as in results.json) and
    its trace figures (``figures``: base64 PNG, :func:`verifier.report.figures.load_figures`)."""
    figures = figures or {}
    parts = _head(res)
    parts += _requirements(res, figures.get("requirement") or {}, figures.get("shown") or {},
                           figures.get("omitted") or ())
    if res.get("sweep"):
        parts += _sweep(res, figures.get("sweep") or ())
    if res.get("search"):
        parts += _search(res)
    if res.get("campaign"):
        parts.append(campaign_html(res["campaign"]))
    if stopped_early_text(res):
        parts.append(f"<p>{_e(stopped_early_text(res))}</p>")
    if not res.get("complete", True):
        parts.append("<p class='fail'>Incomplete: the run was interrupted; this report holds "
                     "the runs that finished.</p>")
    parts += _provenance(res)
    parts.append("</table></body></html>\n")
    return "\n".join(parts)


def _head(res: dict) -> list[str]:
    """Title, verdict, traceability, description, scenario and log mismatches."""
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
             f"<title>{_e(res['title'])}</title><style>{_CSS}</style></head><body>",
             f"<h1>{_v(res)} {_e(res['title'])}</h1>",
             f"<p>File <code>{_e(res['file'])}</code> · id <code>{_e(res['id'])}</code> · "
             f"traceability: <b>{_e(res['source'] or '—')}</b></p>"]
    if res.get("expected_failure"):
        parts.append(f"<p class='xfail'>Expected to fail: {_e(res['expected_failure'])}</p>")
    for text in res.get("unexpected_passes") or ():
        parts.append(f"<p class='fail'>Unexpected pass: {_e(text)}</p>")
    if res.get("description"):
        parts.append(f"<p>{_e(res['description'])}</p>")
    sc = res["scenario"]
    parts.append(f"<p class='small'>Scenario: {sc['duration_s']:g} s, step "
                 f"{sc['step_s'] * 1e3:g} ms, {_e(sc['scheme'])}, seed {sc['seed']}; mode: "
                 f"{_e(res['mode'])}; run status: "
                 f"{_e(res['run']['status'])}, data end at "
                 f"{'—' if res['run']['end_time'] is None else format(res['run']['end_time'], '.3f')}"
                 f" s</p>")
    if res.get("metadata_issues"):
        parts.append("<p class='fail'>The log does not match the file's scenario:</p><ul>"
                     + "".join(f"<li>{_e(i)}</li>" for i in res["metadata_issues"]) + "</ul>")
    return parts


def _requirements(res: dict, drawn: dict, shown: dict, omitted=()) -> list[str]:
    """The requirements table, then each requirement with its figures (none for the ids
    in ``omitted``: beyond the page's figure budget, said once above and at each)."""
    parts = []
    # summary table
    parts.append("<h2>Requirements</h2><table><tr><th>id</th><th>requirement</th>"
                 "<th>source</th><th>check</th><th>verdict</th><th>margin</th>"
                 "<th>worst at</th></tr>")
    for r in res["requirements"]:
        wt = "—" if r["worst_time"] is None else f"{r['worst_time']:.3f} s"
        parts.append(f"<tr><td><a href='#req-{_e(r['id'])}'>{_e(r['id'])}</a></td>"
                     f"<td>{_e(r['text'])}</td><td>{_e(r['source'])}</td>"
                     f"<td><code>{_e(r['check'])}</code> {_e(r['signal'])}</td>"
                     f"<td>{_v(r)}"
                     + (f"<br><span class='small'>{_e(r['expected_failure'])}</span>"
                        if r.get("expected_failure") else "")
                     + f"</td><td>{_margin(r)}</td><td>{wt}</td></tr>")
    parts.append("</table>")
    omitted = set(omitted)
    if omitted:
        n = len(res["requirements"])
        parts.append(f"<p class='small'>Figures are drawn for {n - len(omitted)} of the {n} "
                     "requirements (the failing ones first, then the passing ones in file "
                     f"order); the other {len(omitted)} have none, their verdicts and margins "
                     "are in the table above.</p>")
    for r in res["requirements"]:
        none = "<br><span class='small'>(no figure: beyond the page's figure budget)</span>" \
            if r["id"] in omitted else ""
        parts.append(f"<div class='req' id='req-{_e(r['id'])}'><b>{_e(r['id'])}</b> — "
                     f"{_e(r['text'])} ({_e(r['source'])}) {_verdict(r['passed'])}, margin "
                     f"{_margin(r)}<br><span class='small'>{_e(r['message'])}</span><br>"
                     f"{_img(drawn.get(r['id']), r['id'])}"
                     f"{_img(shown.get(r['id']), r['id'] + ' signals')}{none}</div>")
    return parts


def _sweep(res: dict, overlays) -> list[str]:
    """The sweep table, the overlays of the traced signals over the points and, for one
    axis, the margins against the swept value."""
    parts = []
    sw = res["sweep"]
    ids = [r["id"] for r in res["requirements"]]
    sweep_ok = all(r.get("verdict") in ("pass", "xfail") for p in sw["points"]
                   for r in p["requirements"])
    parts.append(f"<h2>Sweep {_verdict(sw['passed'] or ('xfail' if sweep_ok else False))}"
                 "</h2><table><tr><th>point</th>"
                 + "".join(f"<th>{_e(i)}</th>" for i in ids) + "<th>log</th></tr>")
    for p in sw["points"]:
        point = ", ".join(f"{_e(k)} = {_e(v)}" for k, v in p["values"].items())
        cells = "".join(f"<td>{_v(r)} {_margin(r)}</td>"
                        for r in p["requirements"])
        parts.append(f"<tr><td>{point}</td>{cells}<td class='small'>{_e(p['log'] or '')}"
                     f"</td></tr>")
    parts.append("</table>")
    for sig, png in overlays:
        parts.append(_img(png, f"sweep {sig}"))
    if len(sw["axes"]) == 1:
        axis = sw["axes"][0]
        margins = {i: [next((r["margin"] for r in p["requirements"] if r["id"] == i), None)
                       for p in sw["points"]] for i in ids}
        units = {r["id"]: r["unit"] for r in res["requirements"]}
        parts.append(_img(plots.margin_figure(
            [float(str(x).split()[0]) for x in axis["values"]], margins, units,
            f"{axis['parameter']} [{axis['unit']}]",
            passed=[p["passed"] for p in sw["points"]]),
            "margin against the swept value"))
    return parts


def _search(res: dict) -> list[str]:
    """The capability search: the result, the margins against the value, the runs."""
    parts = []
    s = res["search"]
    found = "no value passed" if s["found"] is None else f"{s['found']:.4g} {_e(s['unit'])}"
    parts.append(f"<h2>Capability search {_v(s)}</h2>"
                 f"<p>{_e(s.get('text') or '')} {('(' + _e(s['source']) + ')') if s.get('source') else ''}"
                 f"</p><p>Largest value of <code>{_e(s['parameter'])}</code> for which all "
                 f"requirements pass: <b>{found}</b> (resolution {s['resolution']:.3g} "
                 f"{_e(s['unit'])}); required at least {s['minimum']:.4g} {_e(s['unit'])}."
                 + (" <span class='fail'>Non-monotone: a value passed above a failure.</span>"
                    if s.get("non_monotone") else "") + "</p>")
    parts.append(_img(plots.search_figure(s, {r["id"]: r["unit"]
                                              for r in res["requirements"]}), "search"))
    parts.append("<table><tr><th>value</th><th>verdict</th><th>failed requirements</th>"
                 "<th>log</th></tr>")
    for e in s["evaluations"]:
        parts.append(f"<tr><td>{e['value']:.5g} {_e(s['unit'])}</td>"
                     f"<td>{_verdict(e['passed'])}</td><td>{_e(', '.join(e['failed']))}</td>"
                     f"<td class='small'>{_e(e['log'] or '')}</td></tr>")
    parts.append("</table>")
    return parts


def _provenance(res: dict) -> list[str]:
    """Date, host, versions, commits, SHA-256 of the inputs and of the log."""
    parts = []
    parts.append("<h2>Provenance</h2><table>")
    wall, meta = res.get("wallclock") or {}, res.get("metadata") or {}
    rows = [("date (UTC)", wall.get("timestamp")), ("host", wall.get("hostname")),
            ("balance-verifier", meta.get("tool_version")),
            ("git commit of the requirement file", (meta.get("git_commit") or "") +
             (" (modified since)" if meta.get("git_modified") else "") or None)]
    rows += [(f"SHA-256 of the {k} FMU", v) for k, v in (meta.get("fmu_sha256") or {}).items()]
    rows += [("SHA-256 of the SSP", meta.get("ssp_sha256"))]
    rows += [(f"design input {k}", v) for k, v in (meta.get("design_inputs") or {}).items()]
    rows += [(f"gain {k}", f"{v:.6g}" if isinstance(v, float) else v)
             for k, v in (meta.get("gains") or {}).items()]
    for k, v in rows:
        if v:
            parts.append(f"<tr><th>{_e(k)}</th><td><code>{_e(v)}</code></td></tr>")
    parts.append(f"<tr><th>log file</th><td><code>{_e(res.get('log') or '—')}</code></td></tr>")
    parts.append(f"<tr><th>{_e(CONTENT_LABEL)}</th><td><code>"
                 f"{_e(res.get('log_sha256_without_wallclock') or '—')}</code></td></tr>")
    file_sha = (f"<code>{_e(res['log_sha256'])}</code>" if res.get("log_sha256") else
                "in <code>runs/SHA256SUMS</code> (it changes with each rerun, with the "
                "wall-clock record)")
    parts.append(f"<tr><th>SHA-256 of the log file</th><td>{file_sha}</td></tr>")
    for k, v in res["tools"].items():
        parts.append(f"<tr><th>{_e(k)}</th><td>{_e(v)}</td></tr>")
    for k, v in (res.get("log_tools") or {}).items():
        parts.append(f"<tr><th>{_e(k)} (recorded in the log)</th><td>{_e(v)}</td></tr>")
    return parts


def combined_html(files: list[dict], links: dict[str, str]) -> str:
    """The summary page of several files (``links``: file -> its page)."""
    rows = "".join(
        f"<tr><td><a href='{_e(links.get(r['file'], ''))}'>{_e(r['file'])}</a></td>"
        f"<td>{_e(r['title'])}</td><td>{_e(r['source'])}</td><td>{_v(r)}</td>"
        f"<td>{r['summary']['failed']}/{r['summary']['requirements']}</td></tr>" for r in files)
    n = sum(r.get("verdict", "pass" if r["passed"] else "fail") in ("pass", "xfail")
            for r in files)
    return (f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>Verification "
            f"summary</title><style>{_CSS}</style></head><body><h1>Verification summary: "
            f"{n}/{len(files)} files pass or fail as expected</h1><table><tr><th>file</th><th>title</th>"
            f"<th>source</th><th>verdict</th><th>failed</th></tr>{rows}</table></body></html>\n")


def write_html(path: str | Path, text: str) -> Path:
    """Write the page ``text`` to ``path`` (UTF-8)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path
