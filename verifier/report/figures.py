"""The figures of a file's page drawn from the runs' signal traces, kept as PNG files beside
``results.json`` so that the page can be rendered again from the files alone
(``verify report``).

results.json holds every number the reports print, but not the signal traces (thousands of
samples per signal and run): the figures drawn from them - each requirement's signal with
its acceptance tube, the signals a requirement shows (``show:``), the overlay of a signal
over the sweep points - are written once, as the PNG bytes the page embeds, to
``figures/`` and named in results.json's ``figures`` object with their SHA-256::

    {"requirement": {id: {"file", "sha256"} | null},
     "shown": {id: {"file", "sha256"}},
     "sweep": [{"signal", "file", "sha256"}],      # file null: no point has the signal
     "omitted": [id]}                              # not drawn: beyond MAX_FIGURES

A page draws at most :data:`MAX_FIGURES` requirement figures: the failing requirements
first, then the passing ones, each in file order. A figure costs about 0.1 s of CPU
(matplotlib lays out and rasterises every tick label and the legend), a requirement's
evaluation and its lines in the reports well under 1 ms, so a file of 5,000 requirements
would otherwise spend ten minutes drawing pictures nobody scrolls through. The ids left
out are listed in ``omitted`` and the page says so; every number stays in the tables.

Why the images and not the traces: the page is then rebuilt byte for byte whatever
matplotlib does on another machine, the rebuild needs no plotting, and the folder stays
the size of the figures, not of the runs. Figures drawn from numbers results.json holds
(margins against a swept or searched value, campaign histograms) are drawn from those
numbers when the page is rendered.
"""

from __future__ import annotations

import base64
import hashlib
from pathlib import Path

from ..errors import InputError
from . import plots

#: folder of the figure files, beside results.json
FOLDER = "figures"
#: requirement figures drawn per page (failing requirements first; see the module docstring)
MAX_FIGURES = 40


def drawn_ids(results) -> set[str]:
    """The ids of ``results`` (CheckResults, in file order) whose figures are drawn: the
    failing ones first, then the passing ones, in file order, at most :data:`MAX_FIGURES`."""
    order = [r.id for r in results if not r.passed] + [r.id for r in results if r.passed]
    return set(order[:MAX_FIGURES])


def trace_figures(outcome) -> dict:
    """The trace figures of ``outcome`` (a FileOutcome) as base64 PNG (None: nothing to
    draw): ``{"requirement": {id: png}, "shown": {id: png}, "sweep": [(signal, png)],
    "omitted": [id]}`` (``omitted``: not drawn, beyond :data:`MAX_FIGURES`)."""
    rf = outcome.rf
    shows = {q.id: q.show for q in rf.requirements if getattr(q, "show", None)}
    out: dict = {"requirement": {}, "shown": {}, "sweep": [], "omitted": []}
    drawn = drawn_ids(outcome.nominal.results)
    for r in outcome.nominal.results:
        if r.id not in drawn:
            out["requirement"][r.id] = None
            out["omitted"].append(r.id)
            continue
        out["requirement"][r.id] = plots.requirement_figure(r)
        if r.id in shows:
            extra = plots.signals_figure(outcome.nominal.traces, shows[r.id],
                                         f"{r.id}: shown with it")
            if extra:
                out["shown"][r.id] = extra
    for sig in _sweep_signals(outcome.sweep):
        # the requirement whose unit the traces are in (the first naming the signal):
        # its transform (abs) and thresholds are drawn, if it bounds this signal
        req = next((r for r in rf.requirements if sig in (r.signal, r.reference)), None)
        req = req if req is not None and req.signal == sig else None
        out["sweep"].append((sig, plots.sweep_figure(outcome.sweep, sig, req)))
    return out


def _sweep_signals(points) -> list[str]:
    """The signals the sweep points kept traces of, in the order they were kept."""
    names: list[str] = []
    for p in points:
        names += [n for n in p.traces if n not in names]
    return names


def write_figures(outcome, out_dir: str | Path) -> dict:
    """Write the trace figures of ``outcome`` to ``out_dir/figures/``; return the
    ``figures`` object of results.json. Figure files of an earlier report there go first,
    so the folder holds only what results.json names."""
    folder = Path(out_dir) / FOLDER
    for old in folder.glob("*.png") if folder.is_dir() else ():
        old.unlink()
    figs = trace_figures(outcome)

    def put(png: str | None, name: str) -> dict | None:
        if png is None:
            return None
        data = base64.b64decode(png)
        folder.mkdir(parents=True, exist_ok=True)
        (folder / name).write_bytes(data)
        return {"file": f"{FOLDER}/{name}", "sha256": hashlib.sha256(data).hexdigest()}

    ids = list(figs["requirement"])
    ref = {
        "requirement": {rid: put(png, f"requirement-{i + 1}.png")
                        for i, (rid, png) in enumerate(figs["requirement"].items())},
        "shown": {rid: put(png, f"shown-{ids.index(rid) + 1}.png")
                  for rid, png in figs["shown"].items()},
        "sweep": [{"signal": sig, **(put(png, f"sweep-{j + 1}.png")
                                     or {"file": None, "sha256": None})}
                  for j, (sig, png) in enumerate(figs["sweep"])],
    }
    if figs["omitted"]:   # only then, so results.json of a short file is as before
        ref["omitted"] = figs["omitted"]
    return ref


def load_figures(ref: dict | None, base: Path, results: str, line) -> dict:
    """The figures results.json names (``ref``, paths relative to ``base``) as base64 PNG,
    in the shape :func:`trace_figures` returns. A missing file, or one whose SHA-256 is not
    the one recorded, is an :class:`InputError` naming results.json, the line (``line``:
    field path -> line) and the field."""
    if not ref:
        return {"requirement": {}, "shown": {}, "sweep": [], "omitted": []}

    def get(entry: dict | None, field: str) -> str | None:
        if entry is None or entry.get("file") is None:
            return None
        path = base / entry["file"]
        try:
            data = path.read_bytes()
        except OSError as exc:
            raise InputError(f"the figure {entry['file']} cannot be read: "
                             f"{exc.strerror or exc}", file=results, line=line(field),
                             field=field) from None
        if hashlib.sha256(data).hexdigest() != entry["sha256"]:
            raise InputError(f"the figure {entry['file']} is not the one results.json "
                             "records (its SHA-256 differs)", file=results, line=line(field),
                             field=field)
        return base64.b64encode(data).decode("ascii")

    return {
        "requirement": {rid: get(e, f"figures.requirement.{rid}")
                        for rid, e in ref["requirement"].items()},
        "shown": {rid: get(e, f"figures.shown.{rid}") for rid, e in ref["shown"].items()},
        "sweep": [(e["signal"], get(e, f"figures.sweep.{j}"))
                  for j, e in enumerate(ref["sweep"])],
        "omitted": list(ref.get("omitted") or ()),
    }
