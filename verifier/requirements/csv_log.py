"""CSV logs of other tools as evaluation input.

A CSV log has a time column and one column per signal, with the units declared in the
requirement file's ``csv:`` block; it carries no metadata, so nothing but the time span can
be checked against the file.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..names import did_you_mean
from ..units import convert
from .loader import RequirementFile
from .recorded import RecordedRun
from .signals import catalog_from_units


@dataclass
class CsvSignal:
    t: np.ndarray
    values: np.ndarray
    unit: str
    type: str = "Real"


def read_csv_log(path: Path, rf: RequirementFile) -> RecordedRun:
    """Read the CSV log ``path`` in the layout of ``rf``'s ``csv:`` block (time in SI)."""
    layout = rf.csv
    if layout is None:
        raise InputError("a CSV log needs a 'csv:' block in the requirement file declaring "
                         "the time column and the signals' units", file=rf.path, line=1)
    try:
        # utf-8-sig: spreadsheet exports often start with a byte-order mark
        with open(path, newline="", encoding="utf-8-sig") as f:
            rows = list(csv.reader(f, delimiter=layout.delimiter))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise InputError(f"cannot read CSV log: {exc}", file=str(path)) from None
    if len(rows) < 2:
        raise InputError("CSV log has no data rows", file=str(path), line=1)
    header = [h.strip() for h in rows[0]]
    seen: dict[str, int] = {}
    for j, h in enumerate(header):
        if h in seen:   # which of the two would a signal read?
            raise InputError(f"column name '{h}' appears twice (columns {seen[h] + 1} and "
                             f"{j + 1})", file=str(path), line=1)
        seen[h] = j
    data = rows[1:]

    def col(name: str, what: str) -> np.ndarray:
        if name not in header:
            raise InputError(f"no column '{name}' for {what}{did_you_mean(name, header)}",
                             file=str(path), line=1)
        j = header.index(name)
        out = np.empty(len(data))
        for i, row in enumerate(data):
            try:
                out[i] = float(row[j])
            except (ValueError, IndexError):
                raise InputError(f"column '{name}': not a number: "
                                 f"{row[j] if j < len(row) else '(missing)'!r}",
                                 file=str(path), line=i + 2) from None
            if not math.isfinite(out[i]):   # no margin can be measured on it
                raise InputError(f"column '{name}': not a finite number: {row[j]!r}",
                                 file=str(path), line=i + 2)
        return out

    t = col(layout.time_column, "the time") * convert(1.0, layout.time_unit, "s")
    if len(t) > 1 and np.any(np.diff(t) <= 0):
        i = int(np.argmax(np.diff(t) <= 0)) + 3
        raise InputError("time column is not strictly increasing", file=str(path), line=i)
    signals = {name: CsvSignal(t, col(column, name), unit)
               for name, (column, unit) in layout.columns.items()}
    catalog = catalog_from_units({n: u for n, (_, u) in layout.columns.items()},
                                 origin=f"the csv block of {Path(rf.path).name}")
    issues = []
    if len(t) and (t[0] > rf.scenario.start + 1e-9 or t[-1] < rf.scenario.stop - 1e-9):
        issues.append(f"the CSV log covers [{t[0]:g} s, {t[-1]:g} s], the scenario "
                      f"[{rf.scenario.start:g} s, {rf.scenario.stop:g} s]")
    return RecordedRun(signals=signals, events=[], status="ok", catalog=catalog, issues=issues,
                       kind="csv")
