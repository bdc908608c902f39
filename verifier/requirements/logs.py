"""Recorded runs as evaluation input: MCAP logs of our master, CSV logs of other tools.

An MCAP log carries its scenario (the text of the file it was run from), so it is checked
against the requirement file's scenario: evaluating a log of another scenario would verify
nothing, hence every difference is reported (and fails the file). A CSV log has a time
column and one column per signal, with the units declared in the requirement file's
``csv:`` block; it carries no metadata, so nothing can be checked against it.
"""

from __future__ import annotations

import csv
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..units import ureg
from .loader import RequirementFile
from .signals import SignalCatalog, SignalInfo, catalog_from_units, fmi_unit_to_pint


@dataclass
class CsvSignal:
    t: np.ndarray
    values: np.ndarray
    unit: str
    type: str = "Real"


@dataclass
class RecordedRun:
    signals: dict
    events: list
    status: str
    catalog: SignalCatalog
    metadata: dict = field(default_factory=dict)
    issues: list[str] = field(default_factory=list)   #: metadata mismatches
    kind: str = "mcap"


def read_recorded(path: str | Path, rf: RequirementFile) -> RecordedRun:
    """Read ``path`` (.mcap or .csv) for evaluating ``rf``."""
    path = Path(path)
    if not path.is_file():
        raise InputError("no such log file", file=str(path))
    if path.suffix.lower() == ".csv":
        return read_csv_log(path, rf)
    from ..log import read_log  # type: ignore[attr-defined]
    data = read_log(path)
    units = {n: s.unit for n, s in data.signals.items()}
    types = {n: getattr(s, "type", "Real") for n, s in data.signals.items()}
    catalog = SignalCatalog({n: SignalInfo(n, _pint_or_blank(u), types[n])
                             for n, u in units.items()}, origin=f"the log {path.name}")
    issues = compare_metadata(data.metadata, rf)
    if getattr(data, "truncated", False):
        issues.append("the log file is truncated (no valid footer): the run did not finish")
    return RecordedRun(signals=data.signals, events=list(data.events),
                       status=str(getattr(data, "status", "ok")), catalog=catalog,
                       metadata=data.metadata, issues=issues)


def _pint_or_blank(unit: str) -> str:
    try:
        return fmi_unit_to_pint(unit)
    except Exception:
        return unit or ""


def read_csv_log(path: Path, rf: RequirementFile) -> RecordedRun:
    layout = rf.csv
    if layout is None:
        raise InputError("a CSV log needs a 'csv:' block in the requirement file declaring "
                         "the time column and the signals' units", file=rf.path, line=1)
    try:
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f, delimiter=layout.delimiter))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise InputError(f"cannot read CSV log: {exc}", file=str(path)) from None
    if len(rows) < 2:
        raise InputError("CSV log has no data rows", file=str(path), line=1)
    header = [h.strip() for h in rows[0]]
    data = rows[1:]

    def col(name: str, what: str) -> np.ndarray:
        if name not in header:
            import difflib
            close = difflib.get_close_matches(name, header, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise InputError(f"no column '{name}' for {what}{hint}", file=str(path), line=1)
        j = header.index(name)
        out = np.empty(len(data))
        for i, row in enumerate(data):
            try:
                out[i] = float(row[j])
            except (ValueError, IndexError):
                raise InputError(f"column '{name}': not a number: "
                                 f"{row[j] if j < len(row) else '(missing)'!r}",
                                 file=str(path), line=i + 2) from None
        return out

    t = col(layout.time_column, "the time") * ureg.Quantity(1.0, layout.time_unit).to("s").magnitude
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


# --------------------------------------------------------------------------------------
# metadata


def _scenario_text(metadata: dict) -> str | None:
    """The scenario file text recorded by the master (record ``scenario``; the key holding
    the text is found by content: the value with a top-level ``scenario:`` block)."""
    rec = metadata.get("scenario") or {}
    preferred = [k for k in ("text", "yaml", "file_text", "source") if k in rec]
    for key in preferred + [k for k in rec if k not in preferred]:
        value = rec[key]
        try:
            decoded = json.loads(value)
            if isinstance(decoded, str):
                value = decoded
        except (ValueError, TypeError):
            pass
        if isinstance(value, str) and re.search(r"^scenario\s*:", value, re.MULTILINE):
            return value
    return None


def compare_metadata(metadata: dict, rf: RequirementFile) -> list[str]:
    """Differences between the log's scenario and the file's scenario (empty if equal)."""
    text = _scenario_text(metadata)
    if text is None:
        return ["the log records no scenario: it cannot be checked against the file"]
    from ..scenario import scenario_from_text
    try:
        logged = scenario_from_text(text, "<log scenario>")
    except InputError as exc:
        return [f"the log's scenario cannot be read: {exc}"]
    mine = rf.scenario
    issues = []
    for name in ("start", "duration", "step", "scheme", "seed"):
        a, b = getattr(logged, name), getattr(mine, name)
        if not _same(a, b):
            issues.append(f"scenario {name}: log {a!r}, file {b!r}")
    if not _same(logged.initial_state, mine.initial_state, fill=0.0):
        issues.append(f"scenario initial_state: log {logged.initial_state}, file "
                      f"{mine.initial_state}")
    if logged.setpoint != mine.setpoint:
        issues.append(f"scenario setpoint: log {logged.setpoint.kind} {logged.setpoint.params}, "
                      f"file {mine.setpoint.kind} {mine.setpoint.params}")
    if logged.push != mine.push:
        issues.append(f"scenario push: log {logged.push}, file {mine.push}")
    if not _same(logged.parameters, mine.parameters):
        issues.append(f"scenario parameters: log {logged.parameters}, file {mine.parameters}")
    return issues


def _same(a, b, fill=None) -> bool:
    if isinstance(a, dict) and isinstance(b, dict):
        keys = set(a) | set(b)
        if fill is None and set(a) != set(b):
            return False
        return all(_same(a.get(k, fill), b.get(k, fill)) for k in keys)
    if isinstance(a, float) or isinstance(b, float):
        try:
            return math.isclose(float(a), float(b), rel_tol=1e-12, abs_tol=1e-15)
        except (TypeError, ValueError):
            return False
    return a == b
