"""``verify plot RUN.mcap SIGNAL... [-o FIG.png]``: signals of a log against time.

One axis per unit (signals in the same unit share one), each signal in the unit its FMU
declares; ``-o`` writes the figure (PNG, SVG or PDF by the suffix), without it an
interactive window opens (matplotlib's default backend; on a machine without a display,
give ``-o``). Events of the run (fallen, FMU errors) are marked on every axis.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError
from ..names import did_you_mean


def add_arguments(parser) -> None:
    """Adds the arguments of ``verify plot`` to ``parser``."""
    parser.add_argument("log", metavar="RUN.mcap", help="a log written by verify or verify "
                        "simulate")
    parser.add_argument("signals", metavar="SIGNAL", nargs="+",
                        help="component.variable, e.g. plant.theta")
    parser.add_argument("-o", "--output", metavar="FIG.png", help="write the figure to this "
                        "file instead of opening a window")


def pick(log, names: list[str], path: str) -> list:
    """The named signals of ``log`` (InputError with did-you-mean on a miss)."""
    out = []
    for name in names:
        for n in name.split(","):
            n = n.strip()
            if not n:
                continue
            if n not in log.signals:
                raise InputError(f"no signal '{n}' in this log{did_you_mean(n, log.signals)}",
                                 file=path)
            out.append((n, log.signals[n]))
    return out


def run(args) -> int:
    """Plots the chosen signals of a log against time in s, one axis per unit; shows the figure
    or writes it to ``-o``. Returns the exit status."""
    import matplotlib
    from ..log import read_log

    log = read_log(args.log)
    chosen = pick(log, args.signals, args.log)
    if args.output:
        if Path(args.output).suffix.lower() not in (".png", ".svg", ".pdf"):
            raise InputError("the figure's file name must end in .png, .svg or .pdf",
                             field="-o")
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    units: dict[str, list] = {}
    for name, sig in chosen:
        units.setdefault(sig.unit or "1", []).append((name, sig))
    fig, axes = plt.subplots(len(units), 1, figsize=(9, 2.6 * len(units) + 0.6), sharex=True,
                             squeeze=False)
    for ax, (unit, items) in zip(axes[:, 0], units.items()):
        for name, sig in items:
            ax.plot(sig.t, sig.values, lw=1, label=name,
                    drawstyle="steps-post" if sig.type != "Real" else "default")
        for e in log.events:
            ax.axvline(e.time, color="C3", lw=0.8, ls=":")
        ax.set_ylabel(f"[{unit}]")
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1, 0].set_xlabel("simulation time t [s]")
    axes[0, 0].set_title(f"{Path(args.log).name}" + (f" (events: " + ", ".join(
        f"{e.kind} at {e.time:g} s" for e in log.events[:3]) + ")" if log.events else ""))
    fig.tight_layout()
    if args.output:
        Path(args.output).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(args.output, dpi=100, metadata={"Software": None}
                    if Path(args.output).suffix.lower() == ".png" else None)
        print(f"figure: {args.output}")
    else:
        plt.show()
    plt.close(fig)
    return 0
