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

_DPI = 90
_MAX_POINTS = 6000   # decimation for drawing only; the worst point is drawn exactly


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
    if result.check == "no_event":
        ax.step(td, yd, where="post", color="C0", label=result.signal)
        ax.set_ylim(-0.1, 1.1)
        ax.set_ylabel(f"{result.signal} (0/1)")
    else:
        name = f"|{result.signal}|" if plot.get("abs") else result.signal
        if lod is not None and hid is not None:
            lo_f = np.where(np.isfinite(lod), lod, np.nan)
            hi_f = np.where(np.isfinite(hid), hid, np.nan)
            if np.isfinite(lo_f).any() and np.isfinite(hi_f).any():
                ax.fill_between(td, lo_f, hi_f, color="C2", alpha=0.18, lw=0,
                                label="accepted (tolerance tube)")
            for edge in (lo_f, hi_f):
                if np.isfinite(edge).any():
                    ax.plot(td, edge, color="C2", lw=0.8)
        if refd is not None:
            ax.plot(td, refd, color="C1", lw=1.0, ls="--", label=result.reference)
        ax.plot(td, yd, color="C0", lw=1.0, label=name)
        ax.set_ylabel(f"{name} [{unit}]")
        if "deadline" in plot:
            ax.axvline(plot["deadline"], color="0.4", ls=":", lw=1, label="deadline")
    if result.worst_time is not None:
        i = int(np.argmin(np.abs(np.asarray(t) - result.worst_time)))
        ax.plot([t[i]], [y[i]], "o", ms=7, mfc="none",
                mec="C3" if not result.passed else "k", mew=1.6,
                label=f"worst point t = {result.worst_time:.3f} s")
    ax.set_xlabel("t [s]")
    ax.grid(True, lw=0.3)
    ax.legend(loc="best", fontsize=7)
    ax.set_title(f"{result.id}: {'pass' if result.passed else 'FAIL'}"
                 + ("" if result.margin is None else f", margin {result.margin:+.4g} {unit}"),
                 fontsize=9)
    fig.tight_layout()
    return _png(fig)


def sweep_figure(points, signal: str) -> str | None:
    """Overlay of one signal over the sweep points (decimated traces)."""
    traces = [(p, p.traces[signal]) for p in points if signal in p.traces]
    if not traces:
        return None
    fig, ax = plt.subplots(figsize=(8.0, 3.0))
    unit = traces[0][1][2]
    for p, (t, v, _) in traces:
        label = ", ".join(f"{k.rpartition('.')[2]}={val}" for k, val in p.values.items())
        ax.plot(t, v, lw=0.9, ls="-" if p.passed else "--",
                label=label + ("" if p.passed else " (FAIL)"))
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"{signal} [{unit}]")
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    return _png(fig)


def search_figure(search: dict) -> str | None:
    """Pass/fail of each search evaluation against the parameter, with the minimum."""
    ev = search["evaluations"]
    if not ev:
        return None
    fig, ax = plt.subplots(figsize=(8.0, 2.2))
    xs = [e["value"] for e in ev]
    ys = [1 if e["passed"] else 0 for e in ev]
    ax.scatter(xs, ys, c=["C2" if y else "C3" for y in ys], zorder=3)
    ax.axvline(search["minimum"], color="k", ls="--", lw=1,
               label=f"required minimum {search['minimum']:g} {search['unit']}")
    if search["found"] is not None:
        ax.axvline(search["found"], color="C2", lw=1,
                   label=f"largest pass {search['found']:.4g} {search['unit']}")
    ax.set_yticks([0, 1], ["fail", "pass"])
    ax.set_ylim(-0.5, 1.5)
    ax.set_xlabel(f"{search['parameter']} [{search['unit']}]")
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=7, loc="center left")
    fig.tight_layout()
    return _png(fig)
