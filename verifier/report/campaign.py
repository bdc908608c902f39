"""The campaign sections of the reports: the pass-probability table with its intervals,
margin percentiles, sensitivity ranking, worst samples with links to their kept logs, a
histogram of each requirement's margins with the threshold (margin 0) drawn, and margin
against the most sensitive varied value; JUnit test cases carrying the statistics as
properties. Rendered from the ``campaign`` object of results.json."""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np

from . import plots


def _e(x) -> str:
    return html.escape(str(x))


def _p(x) -> str:
    return "—" if x is None else f"{x:.4f}"


def _m(x, unit) -> str:
    return "—" if x is None else f"{x:+.4g} {unit}".rstrip()


def _link(log: str | None, base: str = "runs/") -> str:
    """A kept log as a path relative to the report (logs live in ``<out>/runs/``)."""
    return f"{base}{Path(log).name}" if log else ""


def _verdict_word(c: dict) -> str:
    if c.get("classification") == "xfail":
        return f"expected failure ({c['expected_failure']})"
    return {"pass": "PASS", "fail": "FAIL", "incomplete": "INCOMPLETE"}[c["verdict"]]


def summary_line(c: dict) -> str:
    """One sentence: samples passed, the pass probability with its interval, the required
    bound, the sampler and seed."""
    pp = c["pass_probability"]
    conf = f"{pp['confidence'] * 100:g} %"
    head = (f"{c['passed']}/{c['samples']} samples pass every requirement"
            + ("" if c["complete"] else f" ({c['samples']} of {c['requested']} requested "
               "finished: interrupted, the verdict is incomplete)"))
    return (f"{head}; pass probability {_p(pp['estimate'])}, {conf} Clopper-Pearson interval "
            f"[{_p(pp['low'])}, {_p(pp['high'])}]; required: lower bound >= "
            f"{c['required']:g}. Sampler {c['sampler']}, seed {c['seed']}.")


def _requirement_rows(c: dict):
    for r in c["requirements"]:
        pp = r["pass_probability"]
        pc = r["margin_percentiles"]
        top = r["sensitivity"][0] if r["sensitivity"] else None
        sens = "—" if top is None else f"{top['parameter']} ({top['rank_correlation']:+.2f})"
        yield (r["id"], r["samples"], r["passed"], _p(pp["estimate"]),
               f"[{_p(pp['low'])}, {_p(pp['high'])}]",
               *(_m(pc.get(k), r["unit"]) if pc else "—" for k in ("min", "p1", "p5", "p50")),
               sens)


_HEAD = ("requirement", "samples", "passed", "estimate", "interval", "min margin", "1 %",
         "5 %", "median", "most sensitive (rank corr.)")


def campaign_markdown(c: dict, h: str = "##") -> list[str]:
    """The Markdown lines of a ``campaign`` object (headings below ``h``)."""
    lines = ["", f"{h}# Campaign: {_verdict_word(c)}", "", summary_line(c), "",
             "| varied | distribution |", "|---|---|"]
    lines += [f"| `{v['parameter']}` | {v['distribution']} |" for v in c["vary"]]
    lines += ["", "| " + " | ".join(_HEAD) + " |", "|" + "---|" * len(_HEAD)]
    for row in _requirement_rows(c):
        lines.append("| " + " | ".join(str(x).replace("|", "\\|") for x in row) + " |")
    if c["sensitivity"]:
        ranked = ", ".join(f"`{s['parameter']}` {s['rank_correlation']:+.2f}"
                           for s in c["sensitivity"])
        lines += ["", f"Rank correlation with passing every requirement: {ranked}."]
    if c["worst"]:
        lines += ["", "Failed samples (first 5):", "", "| sample | failed | values | log |",
                  "|---|---|---|---|"]
        for w in c["worst"]:
            vals = ", ".join(f"{k} = {v}" for k, v in w["values"].items())
            log = f"[{Path(w['log']).name}]({_link(w['log'])})" if w["log"] else "—"
            lines.append(f"| {w['index']} | {', '.join(w['failed'])} | {vals} | {log} |")
    for r in c["requirements"]:
        if not r["worst"] or not r["margin_percentiles"]:
            continue
        lines += ["", f"Lowest margins of `{r['id']}`: " + ", ".join(
            f"sample {w['index']} {_m(w['margin'], r['unit'])}"
            + (f" ([log]({_link(w['log'])}))" if w["log"] else "") for w in r["worst"])]
    return lines


def campaign_html(c: dict) -> str:
    """The HTML section of a ``campaign`` object, its figures drawn from its numbers."""
    word = _verdict_word(c)
    cls = "pass" if c["verdict"] == "pass" else "fail"
    parts = [f"<h2>Campaign <span class='{cls}'>{word}</span></h2>",
             f"<p>{_e(c.get('text') or '')} {('(' + _e(c['source']) + ')') if c.get('source') else ''}"
             f"</p><p>{_e(summary_line(c))}</p>",
             "<table><tr><th>varied</th><th>distribution</th></tr>"
             + "".join(f"<tr><td><code>{_e(v['parameter'])}</code></td>"
                       f"<td>{_e(v['distribution'])}</td></tr>" for v in c["vary"])
             + "</table>",
             "<table><tr>" + "".join(f"<th>{_e(h)}</th>" for h in _HEAD) + "</tr>"
             + "".join("<tr>" + "".join(f"<td>{_e(x)}</td>" for x in row) + "</tr>"
                       for row in _requirement_rows(c)) + "</table>"]
    runs = [r for r in c["runs"] if r is not None]
    for r in c["requirements"]:
        if not r["margin_percentiles"]:
            continue
        margins = [run["margins"].get(r["id"]) for run in runs]
        parts.append(f"<h3>{_e(r['id'])}</h3>")
        parts.append(_img(histogram_figure(margins, r["id"], r["unit"]), f"{r['id']} margins"))
        if r["sensitivity"]:
            top = r["sensitivity"][0]["parameter"]
            xs = [_number(run["values"].get(top)) for run in runs]
            unit = next((v["unit"] for v in c["vary"] if v["parameter"] == top), "")
            label = f"{top} [{unit}]" if unit else top
            parts.append(_img(scatter_figure(xs, margins, label, r["id"], r["unit"]),
                              f"{r['id']} against {top}"))
        if r["worst"]:
            parts.append("<table><tr><th>sample</th><th>margin</th><th>values</th><th>log</th>"
                         "</tr>" + "".join(
                             f"<tr><td>{w['index']}</td><td>{_e(_m(w['margin'], r['unit']))}</td>"
                             f"<td class='small'>{_e(', '.join(f'{k} = {v}' for k, v in w['values'].items()))}</td>"
                             f"<td>{_a(w['log'])}</td></tr>" for w in r["worst"]) + "</table>")
    if c["worst"]:
        parts.append("<h3>Failed samples (first 5)</h3><table><tr><th>sample</th>"
                     "<th>failed</th><th>values</th><th>log</th></tr>" + "".join(
                         f"<tr><td>{w['index']}</td><td>{_e(', '.join(w['failed']))}</td>"
                         f"<td class='small'>{_e(', '.join(f'{k} = {v}' for k, v in w['values'].items()))}</td>"
                         f"<td>{_a(w['log'])}</td></tr>" for w in c["worst"]) + "</table>")
    return "\n".join(parts)


def _a(log) -> str:
    if not log:
        return "—"
    return f"<a href='{_e(_link(log))}'>{_e(Path(log).name)}</a>"


def _img(b64, alt) -> str:
    return "" if not b64 else f'<img alt="{_e(alt)}" src="data:image/png;base64,{b64}">'


def _number(value) -> float:
    """A sampled value as results.json holds it (``17``, ``'3'``, ``'0.51 kg'``: the number,
    then the unit) as a number; a missing one is NaN."""
    if value is None:
        return float("nan")
    if isinstance(value, (int, float)):
        return float(value)
    return float(str(value).split()[0])


def histogram_figure(margins, rid: str, unit: str) -> str | None:
    """Histogram of the measured margins, the threshold (margin 0) drawn; failures without
    a margin (the run stopped) counted in the title."""
    x = np.array([m for m in margins if m is not None], float)
    lost = sum(m is None for m in margins)
    if len(x) == 0:
        return None
    fig, ax = plots.plt.subplots(figsize=(6.4, 2.8))
    ax.hist(x, bins=min(40, max(5, len(x) // 5)), color="#4c78a8")
    ax.axvline(0.0, color="#b3261e", lw=1.5, label="threshold (margin 0)")
    ax.set_xlabel(f"margin of {rid} [{unit}]")
    ax.set_ylabel("samples")
    ax.set_title(f"{rid}: {len(x)} margins" + (f", {lost} runs without a margin" if lost else ""),
                 fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return plots._png(fig)


def scatter_figure(xs, margins, parameter: str, rid: str, unit: str) -> str | None:
    """Margin of ``rid`` against a varied value, failures in red; base64 PNG or None."""
    pts = [(x, m) for x, m in zip(xs, margins) if m is not None and np.isfinite(x)]
    if not pts:
        return None
    x, y = np.array(pts, float).T
    fig, ax = plots.plt.subplots(figsize=(6.4, 2.8))
    ax.scatter(x, y, s=10, color=np.where(y >= 0, "#4c78a8", "#b3261e"))
    ax.axhline(0.0, color="#b3261e", lw=1.0)
    ax.set_xlabel(parameter)
    ax.set_ylabel(f"margin [{unit}]")
    ax.set_title(f"{rid} against the most sensitive varied value", fontsize=9)
    fig.tight_layout()
    return plots._png(fig)


def campaign_junit(suite, counts, classname: str, c: dict, *, time: float = 0.0) -> None:
    """Test cases of a campaign (the file's verdict and one per requirement), each with the
    statistics as properties, added to ``suite`` through the JUnit writer's own case maker."""
    from .junit import _case   # junit.py calls this module: imported here against the cycle

    xfail = c.get("classification") == "xfail"

    def case(name, stats: dict, failed: bool, message: str, t: float = 0.0):
        props = {k: None if v is None else str(v) for k, v in stats.items()}
        if failed and xfail:   # as the writer reports any expected failure
            _case(suite, counts, classname, name, time=t, props=props, kind="skipped",
                  message=f"expected failure: {c['expected_failure']}: {message}",
                  err_type="xfail")
        elif failed:
            _case(suite, counts, classname, name, time=t, props=props, kind="failure",
                  message=message, body=message, err_type="CampaignFailed")
        else:
            _case(suite, counts, classname, name, time=t, props=props)

    pp = c["pass_probability"]
    common = {"required": c["required"], "confidence": pp["confidence"],
              "sampler": c["sampler"], "seed": c["seed"], "requested": c["requested"]}
    case("campaign", {"samples": c["samples"], "passed": c["passed"],
                      "estimate": pp["estimate"], "low": pp["low"], "high": pp["high"],
                      "verdict": c["verdict"], **common},
         c["verdict"] != "pass", f"campaign {c['verdict']}: {summary_line(c)}", time)
    for r in c["requirements"]:
        rp = r["pass_probability"]
        stats = {"samples": r["samples"], "passed": r["passed"], "estimate": rp["estimate"],
                 "low": rp["low"], "high": rp["high"], **common}
        stats.update({f"margin_{k}": v for k, v in r["margin_percentiles"].items()})
        if r["sensitivity"]:
            stats["most_sensitive"] = r["sensitivity"][0]["parameter"]
            stats["rank_correlation"] = r["sensitivity"][0]["rank_correlation"]
        low_ok = rp["low"] >= c["required"]
        case(f"campaign {r['id']}", stats, not (low_ok and c["complete"]),
             f"{r['id']}: {r['passed']}/{r['samples']} pass, lower bound {_p(rp['low'])} "
             f"< required {c['required']:g}" if c["complete"] else
             f"{r['id']}: campaign interrupted")
