"""Report figures, rendered with matplotlib (Agg) to PNG bytes embedded as base64.

PNG metadata is cleared so the same data give the same bytes.
"""

from __future__ import annotations

import base64
import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..requirements.operators import operator  # noqa: E402

_DPI = 90
#: margins of the 8 x 3 in requirement figure (room for tick labels, axis labels, title)
_MARGINS = {"left": 0.1, "right": 0.98, "bottom": 0.16, "top": 0.9}
_MAX_POINTS = 6000   # decimation for drawing only; the worst point is drawn exactly


def _layout(fig, *, left: float = 0.1) -> None:
    """Fixed margins in inches (room for tick labels, axis labels, a title line), not
    tight_layout(): it renders the whole figure once more to measure it, 40 % of a
    figure's cost."""
    h = fig.get_figheight()
    fig.subplots_adjust(left=left, right=0.98, bottom=0.48 / h, top=1.0 - 0.3 / h,
                        hspace=0.12 * 3.0 / max(h, 3.0) if len(fig.axes) > 1 else None)


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=_DPI, metadata={"Software": None})
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _decimate(*arrays):
    n = len(arrays[0])
    step = max(1, n // _MAX_POINTS)
    return [None if a is None else np.asarray(a)[::step] for a in arrays]


def requirement_figure(result, *, signal_unit_label: str | None = None) -> str | None:
    """Signal vs reference with the acceptance tube and the worst point; base64 PNG."""
    plot = result.plot
    if not plot or "t" not in plot or len(plot["t"]) == 0:
        return None
    t, y = plot["t"], plot["y"]
    ref, lo, hi = plot.get("reference"), plot.get("lower"), plot.get("upper")
    td, yd, refd, lod, hid = _decimate(t, y, ref, lo, hi)
    fig, ax = plt.subplots(figsize=(8.0, 3.0))
    unit = result.unit or ""
    data = dict(plot, t=td, y=yd, reference=refd, lower=lod, upper=hid)
    # the operator draws its own figure (a Boolean's steps, a settling deadline, a tube)
    operator(result.check).plot(ax, data, result)
    if result.worst_time is not None:
        i = int(np.argmin(np.abs(np.asarray(t) - result.worst_time)))
        ax.plot([t[i]], [y[i]], "o", ms=7, mfc="none",
                mec="C3" if not result.passed else "k", mew=1.6,
                label=f"worst point t = {result.worst_time:.3f} s")
    ax.set_xlabel("t [s]")
    ax.grid(True, lw=0.3)
    ax.legend(loc="best", fontsize=7)
    # y given: the title is not re-placed above the tick labels' bounding box at every draw
    # (a quarter of the drawing; the x axis has no ticks at the top)
    ax.set_title(f"{result.id}: {'pass' if result.passed else 'FAIL'}"
                 + ("" if result.margin is None else f", margin {result.margin:+.4g} {unit}"),
                 fontsize=9, y=1.0)
    # fixed margins, not tight_layout(): it renders the whole figure once more to measure it,
    # 40 % of this figure's cost, the largest part of a requirement's in a report
    fig.subplots_adjust(**_MARGINS)
    return _png(fig)


def _bounds_in_unit(req) -> list[tuple[str, float]]:
    """The requirement's thresholds in its own unit, as (label, value)."""
    if req is None:
        return []
    p, out = req.params, []
    for key in ("below", "above"):
        if key in p:
            out.append((f"{key} {req.raw[key]}", float(req.value_in_unit(p[key]))))
    if "target" in p and "band" in p:
        for sign, word in ((1, "+"), (-1, "-")):
            out.append((f"{req.raw['target']} {word} {req.raw['band']}",
                        float(req.value_in_unit(p["target"] + sign * p["band"]))))
    return out


def sweep_figure(points, signal: str, requirement=None) -> str | None:
    """Overlay of one signal over the sweep points (decimated traces), transformed as the
    check ``requirement`` takes it (``|signal|`` with ``abs: true``) and with its thresholds."""
    traces = [(p, p.traces[signal]) for p in points if signal in p.traces]
    if not traces:
        return None
    absolute = bool(requirement is not None and requirement.params.get("abs"))
    fig, ax = plt.subplots(figsize=(8.0, 3.0))
    unit = traces[0][1][2]
    for p, (t, v, _) in traces:
        label = ", ".join(f"{k.rpartition('.')[2]}={val}" for k, val in p.values.items())
        ax.plot(t, np.abs(v) if absolute else v, lw=0.9, ls="-" if p.passed else "--",
                label=label + ("" if p.passed else " (FAIL)"))
    for label, value in _bounds_in_unit(requirement):
        ax.axhline(value, color="C3", lw=1.0, ls=":", label=f"{requirement.id}: {label}")
    name = f"|{signal}|" if absolute else signal
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"{name} [{unit}]")
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=6, ncol=2)
    _layout(fig)
    return _png(fig)


def margin_figure(xs: list[float], margins: dict[str, list], units: dict[str, str],
                  xlabel: str, *, minimum: float | None = None, found: float | None = None,
                  passed: list[bool] | None = None) -> str | None:
    """Margin of each requirement against the swept or searched value (one panel per
    requirement, in its own unit), the zero line, the required minimum and the result."""
    ids = [i for i, m in margins.items() if any(v is not None for v in m)]
    if not xs or not ids:
        return None
    fig, axes = plt.subplots(len(ids), 1, figsize=(8.0, 1.7 * len(ids) + 0.8), sharex=True,
                             squeeze=False)
    order = np.argsort(xs)
    x = np.asarray(xs, dtype=float)[order]
    for ax, rid in zip(axes[:, 0], ids):
        m = np.array([np.nan if v is None else v for v in margins[rid]], dtype=float)[order]
        ax.plot(x, m, "-", color="0.6", lw=0.8)
        ok = m >= 0
        ax.plot(x[ok], m[ok], "o", color="C2", ms=4)
        ax.plot(x[~ok & np.isfinite(m)], m[~ok & np.isfinite(m)], "o", color="C3", ms=4)
        if passed is not None:   # runs without a margin (a fall): marked on the zero line
            pa = np.asarray(passed)[order]
            gone = ~np.isfinite(m)
            ax.plot(x[gone], np.zeros(gone.sum()), "x", color="C3" if not pa[gone].all()
                    else "C2", ms=6)
        ax.axhline(0.0, color="k", lw=0.8)
        if minimum is not None:
            ax.axvline(minimum, color="k", ls="--", lw=1)
        if found is not None:
            ax.axvline(found, color="C2", lw=1)
        ax.set_ylabel(f"{rid}\n[{units.get(rid) or '1'}]", fontsize=7)
        ax.grid(True, lw=0.3)
    axes[-1, 0].set_xlabel(xlabel)
    title = "margin against the value (x: no margin, the run stopped)"
    if minimum is not None:
        title += f"; dashed: required minimum {minimum:g}"
    if found is not None:
        title += f"; green: largest pass {found:.4g}"
    axes[0, 0].set_title(title, fontsize=8, y=1.0)
    _layout(fig, left=0.12)
    return _png(fig)


def search_figure(search: dict, units: dict[str, str] | None = None) -> str | None:
    """Margin of each requirement against the searched value, with the required minimum
    and the largest passing value."""
    ev = search["evaluations"]
    if not ev:
        return None
    ids: list[str] = []
    for e in ev:
        ids += [i for i in e["margins"] if i not in ids]
    margins = {i: [e["margins"].get(i) for e in ev] for i in ids}
    return margin_figure([e["value"] for e in ev], margins, units or {},
                         f"{search['parameter']} [{search['unit']}]",
                         minimum=search["minimum"], found=search["found"],
                         passed=[e["passed"] for e in ev])


def signals_figure(traces: dict, names: list[str], title: str) -> str | None:
    """Extra signals a requirement shows (``show:``), one panel per signal."""
    names = [n for n in names if n in traces]
    if not names:
        return None
    fig, axes = plt.subplots(len(names), 1, figsize=(8.0, 1.8 * len(names) + 0.6),
                             sharex=True, squeeze=False)
    for ax, name in zip(axes[:, 0], names):
        t, v, unit = traces[name]
        ax.plot(t, v, lw=0.9, color="C4")
        ax.set_ylabel(f"{name}\n[{unit or '1'}]", fontsize=7)
        ax.grid(True, lw=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    axes[0, 0].set_title(title, fontsize=8, y=1.0)
    _layout(fig, left=0.12)
    return _png(fig)
