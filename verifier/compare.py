"""Compare a run with a baseline run, signal by signal, within tolerances.

The tolerance of a signal y against its baseline b, as Simulink Test's baseline criteria:
an absolute tolerance ``abs_tol`` (in the signal's unit), a relative tolerance ``rel_tol``
(a fraction of |b|) and a time tolerance ``time_tol`` [s] that allows lead and lag. At each
sample t of the run,

    d(t)   = min over tau in [-time_tol, time_tol] of |y(t) - b(t - tau)|
    tol(t) = max(abs_tol, rel_tol * |b(t)|)

and the signal is within tolerance when d(t) <= tol(t) everywhere; its **margin** is
min_t (tol(t) - d(t)), in the signal's unit (negative: outside by that much). ``b`` is the
linear interpolation of the baseline's samples, so d(t) is exact on the sampled data
(:func:`verifier.requirements.checks.tracking_distance`, with the window centred on t).
The comparison covers the time span both runs have; a run that stops before the baseline
ends fails (``the run ends at ...``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .requirements.checks import tracking_distance
from .units import convert


@dataclass
class SignalComparison:
    """The comparison of one signal; values in ``unit`` (the baseline's unit)."""

    name: str
    unit: str
    passed: bool
    margin: float | None          #: min_t (tol - d); None when there is nothing to compare
    max_difference: float | None  #: max_t d(t)
    worst_time: float | None      #: where the margin is smallest [s]
    message: str
    abs_tol: float = 0.0
    rel_tol: float = 0.0
    time_tol: float = 0.0
    plot: dict = field(default_factory=dict, repr=False)


def _scale(src: str, dst: str) -> float:
    return float(convert(1.0, src, dst))


def compare_signal(name: str, baseline, run, *, abs_tol: float = 0.0, rel_tol: float = 0.0,
                   time_tol: float = 0.0) -> SignalComparison:
    """Compare ``run`` with ``baseline`` (two :class:`verifier.log.Signal`); ``abs_tol`` in
    the baseline's unit, ``rel_tol`` a fraction, ``time_tol`` in s."""
    unit = baseline.unit or ""
    tb = np.asarray(baseline.t, float)
    b = np.asarray(baseline.values, float)
    tr = np.asarray(run.t, float)
    try:
        y = np.asarray(run.values, float) * _scale(run.unit or "", unit)
    except Exception:
        return SignalComparison(name, unit, False, None, None, None,
                                f"the run has {name} in {run.unit or '1'}, the baseline in "
                                f"{unit or '1'}: different dimensions")
    base = dict(abs_tol=abs_tol, rel_tol=rel_tol, time_tol=time_tol)
    if len(tb) == 0 or len(tr) == 0:
        return SignalComparison(name, unit, False, None, None, None,
                                "no samples to compare", **base)
    end = min(tr[-1], tb[-1])
    mask = (tr >= tb[0] - 1e-9) & (tr <= end + 1e-9)
    t, y = tr[mask], y[mask]
    # window [t - T, t + T] = a lag of 2T on the baseline moved T earlier
    d, _, _ = tracking_distance(t, y, tb - time_tol, b, 2.0 * time_tol)
    bt = np.interp(t, tb, b)
    tol = np.maximum(abs_tol, rel_tol * np.abs(bt))
    rho = tol - d
    i = int(np.argmin(rho))
    margin, worst = float(rho[i]), float(t[i])
    passed = bool(margin >= 0)
    msg = (f"largest difference {np.max(d):.6g} {unit} (at t = {t[int(np.argmax(d))]:.4f} s); "
           f"tolerance max({abs_tol:.6g} {unit}, {rel_tol:g} |baseline|) within "
           f"±{time_tol:g} s")
    if tr[-1] < tb[-1] - 1e-9:
        passed = False
        msg = f"the run ends at t = {tr[-1]:.4f} s, the baseline at {tb[-1]:.4f} s; " + msg
    return SignalComparison(name, unit, passed, margin, float(np.max(d)), worst, msg, **base,
                            plot={"t": t, "y": y, "baseline": bt, "lower": bt - tol,
                                  "upper": bt + tol, "difference": d})


def comparable_signals(baseline_signals: dict, run_signals: dict) -> list[str]:
    """Real signals present in both (sorted)."""
    return sorted(n for n, s in baseline_signals.items()
                  if n in run_signals and s.type == "Real" and run_signals[n].type == "Real")


def figure(c: SignalComparison, path) -> None:
    """Baseline, run, tolerance band and difference of one signal, as a PNG."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p = c.plot
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 5), sharex=True,
                                  gridspec_kw={"height_ratios": [2, 1]})
    ax.fill_between(p["t"], p["lower"], p["upper"], color="C0", alpha=0.15,
                    label="tolerance")
    ax.plot(p["t"], p["baseline"], "C0", lw=1, label="baseline")
    ax.plot(p["t"], p["y"], "C3" if not c.passed else "C2", lw=1, ls="--", label="run")
    ax.set_ylabel(f"{c.name} [{c.unit or '1'}]")
    ax.set_title(f"{c.name}: {'within tolerance' if c.passed else 'OUTSIDE tolerance'}")
    ax.legend(loc="best", fontsize=8)
    ax2.plot(p["t"], p["difference"], "k", lw=0.8, label="difference (after time tolerance)")
    ax2.plot(p["t"], p["upper"] - p["baseline"], "C0", lw=0.8, ls=":", label="tolerance")
    if c.worst_time is not None:
        ax2.axvline(c.worst_time, color="C3", lw=0.8)
    ax2.set_xlabel("t [s]")
    ax2.set_ylabel(f"[{c.unit or '1'}]")
    ax2.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90, metadata={"Software": None})
    plt.close(fig)
