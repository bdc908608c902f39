"""``verify export RUN.mcap --csv OUT.csv [--signals A,B]``: signals of a log as CSV.

One row per logged time (the master's communication points), a ``time [s]`` column, then
one column per signal headed ``name [unit]`` in the unit its FMU declares; floats are
written as shortest round-trip text, so the values read back bit-exact. Signals logged at
different times (a log from another tool) are put on the union of their times, empty where
a signal has no sample. Written by Python's csv module.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from ..errors import InputError
from .plot import pick


def add_arguments(parser) -> None:
    """Adds the arguments of ``verify export`` to ``parser``."""
    parser.add_argument("log", metavar="RUN.mcap", help="a log written by verify or verify "
                        "simulate")
    parser.add_argument("--csv", metavar="OUT.csv", required=True, help="CSV file to write")
    parser.add_argument("--signals", metavar="A,B", action="append",
                        help="signals to export, comma-separated or repeated (default: all)")


def _cell(v) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "1" if v else "0"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return repr(float(v))


def run(args) -> int:
    """Writes the chosen signals of a log to CSV on the union of their time axes (time in s,
    values in each signal's unit); returns the exit status."""
    from ..log import read_log

    log = read_log(args.log)
    chosen = pick(log, args.signals, args.log) if args.signals else sorted(log.signals.items())
    if not chosen:
        raise InputError("the log has no signals", file=args.log)
    out = Path(args.csv)
    if out.is_dir():
        raise InputError("is a folder, not a file", file=str(out), field="--csv")
    times = np.unique(np.concatenate([np.asarray(s.t, float) for _, s in chosen]))
    columns = []
    for _, sig in chosen:
        idx = np.searchsorted(times, sig.t)
        col: list = [""] * len(times)
        for i, v in zip(idx, sig.values):
            col[i] = _cell(v)
        columns.append(col)
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["time [s]"] + [f"{n} [{s.unit or '1'}]" for n, s in chosen])
        for k, t in enumerate(times):
            w.writerow([repr(float(t))] + [c[k] for c in columns])
    print(f"{len(times)} rows x {len(chosen)} signals: {out}")
    return 0
