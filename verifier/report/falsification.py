"""The falsification sections of the reports of ``verify falsify`` (the file's reports of
the counterexample, or of the run closest to one, carry them): the statistics and the
margin-against-simulations plot, rendered from results.json's ``falsification`` object.

``results.json`` carries a top-level ``falsification`` object::

    {trials, falsified, rate, simulations: [per trial], mean_simulations,
     median_simulations, best: {parameters, robustness, margins, ...}, verdict,
     budget, method, optimizer, vary, per_trial: [...], baseline: {...} | null}
"""

from __future__ import annotations

import html

from . import plots


def margin_figure(campaigns: list[dict]) -> str | None:
    """Lowest normalised margin found so far against the simulation count, one line per
    trial, one colour per method; zero (the violation) drawn."""
    if not any(c["per_trial"] for c in campaigns):
        return None
    plt = plots.plt
    fig, ax = plt.subplots(figsize=(8.0, 3.2))
    for ci, camp in enumerate(campaigns):
        for k, trial in enumerate(camp["per_trial"]):
            rob = [e["robustness"] for e in trial["evaluations"]]
            run_min = [min(rob[:i + 1]) for i in range(len(rob))]
            ax.step(range(1, len(rob) + 1), run_min, where="post", color=f"C{ci}", lw=1.0,
                    alpha=0.8, label=camp["optimizer"] if k == 0 else None)
            if trial["falsified"]:
                ax.plot([trial["simulations"]], [run_min[-1]], "x", color=f"C{ci}", ms=7)
    ax.axhline(0.0, color="C3", lw=1, ls="--", label="violation (margin 0)")
    ax.set_xlabel("simulations")
    ax.set_ylabel("lowest normalised margin so far")
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    return plots._png(fig)


def _stats_rows(camps: list[dict]) -> list[tuple[str, ...]]:
    def num(x, fmt="{:.1f}"):
        return "—" if x is None else fmt.format(x)
    return [(c["optimizer"], f"{c['falsified']}/{c['trials']}", num(c["rate"], "{:.0%}"),
             num(c["mean_simulations"]), num(c["median_simulations"], "{:g}"),
             ", ".join(str(s) for s in c["simulations"]), str(c["budget"]))
            for c in camps]


_HEAD = ("method", "falsified", "rate", "mean simulations", "median simulations",
         "simulations per trial", "budget")


def _best_lines(f: dict) -> list[str]:
    b = f["best"]
    if b is None:
        return []
    what = "Counterexample" if not b["passed"] else "Closest to a violation"
    params = ", ".join(f"{k} = {v}" for k, v in b["parameters"].items())
    margins = ", ".join(
        f"{rid} {m:+.4g}" + ("" if b["margins_in_unit"].get(rid) is None else
                            f" ({b['margins_in_unit'][rid]:+.4g} {b['units'].get(rid, '')})")
        for rid, m in b["margins"].items())
    return [f"{what} (trial {b['trial']}, simulation {b['simulation']}): {params}; "
            f"robustness {b['robustness']:+.4g}; normalised margins: {margins}."]


def falsification_markdown(f: dict) -> str:
    """The Markdown section of a ``falsification`` object."""
    camps = [f] + ([f["baseline"]] if f.get("baseline") else [])
    lines = ["## Falsification", "",
             f"**{f['verdict']}.**" + ("" if f["complete"] else
                                       " *Interrupted: the finished trials only.*"), "",
             "Inputs: " + ", ".join(f"{d['parameter']} ∈ [{d['low']:g}, {d['high']:g}] "
                                    f"{d['unit']}" for d in f["vary"]) + ".", "",
             "| " + " | ".join(_HEAD) + " |", "|" + "---|" * len(_HEAD)]
    lines += ["| " + " | ".join(r) + " |" for r in _stats_rows(camps)]
    lines += [""] + _best_lines(f) + [""]
    return "\n".join(lines) + "\n"


def falsification_html(f: dict) -> str:
    """The HTML section of a ``falsification`` object."""
    camps = [f] + ([f["baseline"]] if f.get("baseline") else [])
    e = html.escape
    rows = "".join("<tr>" + "".join(f"<td>{e(x)}</td>" for x in r) + "</tr>"
                   for r in _stats_rows(camps))
    fig = margin_figure(camps)
    img = f'<img alt="margin against simulations" src="data:image/png;base64,{fig}">' \
        if fig else ""
    note = "" if f["complete"] else "<p class='fail'>Interrupted: the finished trials only.</p>"
    return (f"<h2>Falsification</h2><p><b>{e(f['verdict'])}</b></p>{note}"
            f"<table><tr>{''.join(f'<th>{e(h)}</th>' for h in _HEAD)}</tr>{rows}</table>"
            + "".join(f"<p>{e(x)}</p>" for x in _best_lines(f)) + img)
