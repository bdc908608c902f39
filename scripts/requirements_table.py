#!/usr/bin/env python3
"""Write the table of shipped requirements, with verdicts and margins, into README.md.

The numbers come from the ``results.json`` files written by ``verify requirements/``
(default: ``reports/*/results.json``), never from hand. The table goes between the markers
``<!-- requirements-table:start -->`` and ``<!-- requirements-table:end -->``; if README.md
has no such markers, a section holding them is appended at its end.

    verify requirements/ ; python scripts/requirements_table.py [--results DIR] [--readme README.md]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

START = "<!-- requirements-table:start -->"
END = "<!-- requirements-table:end -->"


def _load(results_dir: Path) -> list[dict]:
    combined = results_dir / "results.json"
    if combined.is_file():
        data = json.loads(combined.read_text(encoding="utf-8"))
        if "files" in data:
            return data["files"]
    files = sorted(results_dir.glob("*/results.json"))
    return [json.loads(p.read_text(encoding="utf-8")) for p in files]


def _margin(r: dict) -> str:
    if r["margin"] is None:
        return "— (run stopped)" if "the run ended" in r.get("message", "") else "—"
    return f"{r['margin']:+.3g} {r['unit']}".rstrip()


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


_CELL = {"pass": "pass", "fail": "**FAIL**", "xfail": "FAIL (expected)",
         "xpass": "**UNEXPECTED PASS**"}


def _verdict(r: dict) -> str:
    return _CELL[r.get("verdict") or ("pass" if r["passed"] else "fail")]


def table(results: list[dict]) -> str:
    lines = ["| file | requirement | source | verdict | margin | worst at |",
             "|---|---|---|---|---|---|"]
    for res in sorted(results, key=lambda r: r["file"]):
        name = f"`{Path(res['file']).name}`"
        for r in res["requirements"]:
            at = "—" if r["worst_time"] is None else f"{r['worst_time']:.2f} s"
            lines.append(f"| {name} | `{r['id']}`: {_cell(r['text'])} | {_cell(r['source'])} | "
                         f"{_verdict(r)} | {_margin(r)} | {at} |")
        sw = res.get("sweep")
        if sw:
            n = len(sw["points"])
            nf = sum(not p["passed"] for p in sw["points"])
            axes = "; ".join(f"{a['parameter']} ∈ {{{', '.join(a['values'])}}}" for a in sw["axes"])
            worst = {}
            for p in sw["points"]:
                for r in p["requirements"]:
                    if r["margin"] is not None and (r["id"] not in worst or
                                                    r["margin"] < worst[r["id"]]["margin"]):
                        worst[r["id"]] = r
            detail = ", ".join(f"{k} {_margin(v)}" for k, v in worst.items())
            lines.append(f"| {name} | sweep {_cell(axes)} | {_cell(res['source'])} | "
                         f"{'pass' if nf == 0 else f'**FAIL** ({nf}/{n})'} | "
                         f"smallest: {_cell(detail) or '—'} | — |")
        s = res.get("search")
        if s:
            found = "none" if s["found"] is None else f"{s['found']:.3g} {s['unit']}"
            if s["found"] is not None and s["first_fail"] is None:
                found = f"≥ {found} (end of range)"
            lines.append(f"| {name} | search: largest {s['parameter']} passing (required ≥ "
                         f"{s['minimum']:g} {s['unit']}) | {_cell(s.get('source') or res['source'])} "
                         f"| {_verdict(s)} | {found} | — |")
        c = res.get("campaign")
        if c:
            lines.append(campaign_row(name, res, c))
    return "\n".join(lines)


def campaign_row(name: str, res: dict, c: dict) -> str:
    """One row: samples passing, the pass probability with its interval, and the most
    sensitive varied value."""
    pp = c["pass_probability"]
    verdict = {"pass": "pass", "fail": "**FAIL**", "incomplete": "**INCOMPLETE**"}[c["verdict"]]
    if c.get("classification") == "xfail":
        verdict = _CELL["xfail"]
    sens = next((r["sensitivity"][0] for r in c["requirements"] if r["sensitivity"]
                 and r["margin_percentiles"]), None)
    est = "—" if pp["estimate"] is None else f"{pp['estimate']:.3f}"
    detail = f"{c['passed']}/{c['samples']} pass, P = {est} [{pp['low']:.3f}, {pp['high']:.3f}]"
    if sens:
        detail += f"; most sensitive: {sens['parameter']} ({sens['rank_correlation']:+.2f})"
    return (f"| {name} | campaign: P(pass) ≥ {c['required']:g} at {pp['confidence']:g} "
            f"confidence ({c['sampler']}, {len(c['vary'])} varied values) | "
            f"{_cell(c.get('source') or res['source'])} | {verdict} | {_cell(detail)} | — |")


def update_readme(readme: Path, text: str) -> None:
    content = readme.read_text(encoding="utf-8") if readme.exists() else ""
    block = f"{START}\n{text}\n{END}"
    if START in content and END in content:
        head, rest = content.split(START, 1)
        _, tail = rest.split(END, 1)
        content = head + block + tail
    else:
        content = content.rstrip("\n") + ("\n\n" if content else "") + \
            "## Shipped requirements\n\nGenerated by `scripts/requirements_table.py` from the " \
            "results of `verify requirements/`.\n\n" + block + "\n"
    readme.write_text(content, encoding="utf-8")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", default="reports", help="folder of the reports (default: reports)")
    ap.add_argument("--readme", default="README.md")
    ap.add_argument("--print", action="store_true", help="print the table instead of writing")
    args = ap.parse_args(argv)
    results = _load(Path(args.results))
    if not results:
        print(f"error: no results.json under {args.results}/ (run 'verify requirements/')",
              file=sys.stderr)
        return 2
    text = table(results)
    if args.print:
        print(text)
    else:
        update_readme(Path(args.readme), text)
        print(f"{args.readme}: table of {len(results)} requirement files updated")
    return 0


if __name__ == "__main__":
    sys.exit(main())
