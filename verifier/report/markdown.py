"""``report.md``: short enough for a CI job summary (e.g. ``$GITHUB_STEP_SUMMARY``)."""

from __future__ import annotations

from pathlib import Path

from .campaign import campaign_markdown
from .results import CONTENT_LABEL, stopped_early_text


def _margin(r: dict) -> str:
    return "—" if r["margin"] is None else f"{r['margin']:+.4g} {r['unit']}".rstrip()


def _time(x) -> str:
    return "—" if x is None else f"{x:.3f} s"


def _esc(text: str) -> str:
    """Text from a requirement file as plain Markdown text: raw HTML (``<script>``,
    ``</td>``) and entities are escaped, a ``|`` cannot split a table cell, one line."""
    text = str(text).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    return text.replace("|", "\\|").replace("\r", " ").replace("\n", " ")


def _digests(res: dict) -> list[str]:
    out = [f"- {CONTENT_LABEL}: `{res.get('log_sha256_without_wallclock') or '—'}`"]
    if res.get("log_sha256"):
        out.append(f"- SHA-256 of the log file: `{res['log_sha256']}`")
    else:
        out.append("- SHA-256 of the log file: in `runs/SHA256SUMS` (it changes with each "
                   "rerun, with the wall-clock record)")
    return out


_HEAD = {"pass": "PASS", "fail": "FAIL", "xfail": "EXPECTED FAILURE",
         "xpass": "UNEXPECTED PASS"}
_CELL = {"pass": "pass", "fail": "**FAIL**", "xfail": "FAIL (expected)",
         "xpass": "**UNEXPECTED PASS**"}


def _verdict(r: dict) -> str:
    """A table cell: the verdict, expected failures included."""
    return _CELL[r.get("verdict") or ("pass" if r["passed"] else "fail")]


def _run_lines(res: dict) -> list[str]:
    """Date, host, tool version, git commit, FMU SHA-256, design inputs and gains."""
    meta, wall = res.get("metadata") or {}, res.get("wallclock") or {}
    out = [f"- date: {wall.get('timestamp') or '—'} UTC; host: "
           f"{wall.get('hostname') or '—'}; balance-verifier {meta.get('tool_version', '—')}"]
    if meta.get("git_commit"):
        out.append(f"- requirement file at git commit `{meta['git_commit']}`"
                   + (" (modified since)" if meta.get("git_modified") else ""))
    for k, v in (meta.get("fmu_sha256") or {}).items():
        out.append(f"- SHA-256 of the {k} FMU: `{v}`")
    if meta.get("ssp_sha256"):
        out.append(f"- SHA-256 of the SSP: `{meta['ssp_sha256']}`")
    if meta.get("design_inputs"):
        out.append("- design inputs: " + "; ".join(f"{k} = {v}" for k, v in
                                                   meta["design_inputs"].items()))
    if meta.get("gains"):
        out.append("- gains under test: " + ", ".join(f"{k} = {v:.6g}" if isinstance(v, float)
                                                      else f"{k} = {v}"
                                                      for k, v in meta["gains"].items()))
    return out


def file_markdown(res: dict, level: int = 2) -> str:
    """The Markdown section of one file's results (headings at ``level``)."""
    h = "#" * level
    verdict = _HEAD[res.get("verdict") or ("pass" if res["passed"] else "fail")]
    lines = [f"{h} {verdict}: {_esc(res['title'])} (`{res['file']}`)", ""]
    if res.get("expected_failure"):
        lines += [f"Expected to fail: {_esc(res['expected_failure'])}", ""]
    for text in res.get("unexpected_passes") or ():
        lines += [f"**Unexpected pass**: {_esc(text)}", ""]
    if res.get("source"):
        lines += [f"Source: {_esc(res['source'])}", ""]
    if res.get("metadata") or res.get("wallclock"):
        lines += [*_run_lines(res), ""]
    if res.get("log"):
        lines += [f"Log: `{res['log']}`", "", *_digests(res), ""]
    for issue in res.get("metadata_issues") or []:
        lines.append(f"- **log does not match the scenario**: {_esc(issue)}")
    if res.get("metadata_issues"):
        lines.append("")
    lines += ["| requirement | source | verdict | margin | worst at | detail |",
              "|---|---|---|---|---|---|"]
    for r in res["requirements"]:
        why = f" Expected to fail: {_esc(r['expected_failure'])}." \
            if r.get("expected_failure") and r["expected_failure"] != res.get("expected_failure") \
            else ""
        lines.append(f"| `{r['id']}` {_esc(r['text'])}{why} | {_esc(r['source'])} | "
                     f"{_verdict(r)} | {_margin(r)} | "
                     f"{_time(r['worst_time'])} | {_esc(r['message'])} |")
    sw = res.get("sweep")
    if sw:
        lines += ["", f"{h}# Sweep ({len(sw['points'])} points, "
                  f"{'all pass' if sw['passed'] else 'failures'})", ""]
        ids = [r["id"] for r in res["requirements"]]
        lines += ["| point | " + " | ".join(f"`{i}`" for i in ids) + " |",
                  "|---|" + "---|" * len(ids)]
        for p in sw["points"]:
            point = _esc(", ".join(f"{k} = {v}" for k, v in p["values"].items()))
            cells = []
            for r in p["requirements"]:
                cells.append(("" if r["passed"] else _verdict(r) + " ") + _margin(r))
            lines.append(f"| {point} | " + " | ".join(cells) + " |")
    s = res.get("search")
    if s:
        found = "no value passed" if s["found"] is None else f"{s['found']:.4g} {s['unit']}"
        above = "" if s["first_fail"] is None else \
            f", first failure at {s['first_fail']:.4g} {s['unit']}"
        lines += ["", f"{h}# Capability search: {_esc(s['parameter'])}", "",
                  f"{_verdict(s).upper() if s['passed'] else _verdict(s)}: largest passing "
                  f"value {found}"
                  f"{above} (resolution {s['resolution']:.3g} {s['unit']}); required at least "
                  f"{s['minimum']:.4g} {s['unit']}. {len(s['evaluations'])} runs."]
        if s.get("non_monotone"):
            lines.append("Warning: a value passed above a failing one (the pass set is not an "
                         "interval); the bracket shown is around the first failure.")
    if res.get("campaign"):
        lines += campaign_markdown(res["campaign"], h)
    if stopped_early_text(res):
        lines += ["", _esc(stopped_early_text(res))]
    if not res.get("complete", True):
        lines += ["", "**Incomplete**: the run was interrupted; this report holds the runs that "
                  "finished."]
    return "\n".join(lines) + "\n"


def combined_markdown(files: list[dict]) -> str:
    """The summary table of several files' results."""
    n_pass = sum(r.get("verdict", "pass" if r["passed"] else "fail") == "pass" for r in files)
    n_x = sum(r.get("verdict") == "xfail" for r in files)
    lines = [f"# Verification summary: {n_pass}/{len(files)} files pass"
             + (f", {n_x} expected failures" if n_x else ""), "",
             "| file | verdict | requirements failed | sweep points failed | search |",
             "|---|---|---|---|---|"]
    for r in files:
        s = r.get("search")
        search = "—" if not s else (
            f"{_verdict(s)}: "
            f"{'none' if s['found'] is None else format(s['found'], '.4g')} {s['unit']} "
            f"(≥ {s['minimum']:g})")
        lines.append(f"| `{r['file']}` | {_verdict(r)} | "
                     f"{r['summary']['failed']}/{r['summary']['requirements']} | "
                     f"{r['summary']['sweep_failed']}/{r['summary']['sweep_points']} | {search} |")
    return "\n".join(lines) + "\n"


def write_markdown(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` (UTF-8)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path
