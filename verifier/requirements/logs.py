"""Recorded runs as evaluation input: MCAP logs of our master, CSV logs of other tools.

An MCAP log carries its scenario (the text of the file it was run from), the run settings
(step, scheme, seed) and every FMU parameter value the master set, so it is checked against
the requirement file: the scenario, the run settings, and the parameter values the file
implies (its ``vehicle:`` and ``design:`` overrides as the master turns them into FMU
parameters, :func:`verifier.master.run.model_parameters`, and the scenario's own,
:func:`verifier.scenario.scenario_parameters`). Evaluating a log of another run would verify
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
from typing import Any

import numpy as np

from ..errors import InputError, ToolError
from ..log.writer import META_PARAMETERS, META_RUN, META_SIGNALS
from ..names import did_you_mean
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
    #: names ``scenario.parameters`` may use (None: the signal catalogue)
    parameters: SignalCatalog | None = None


def read_recorded(path: str | Path, rf: RequirementFile) -> RecordedRun:
    """Read ``path`` (.mcap or .csv) for evaluating ``rf``."""
    path = Path(path)
    if not path.is_file():
        raise InputError(_missing_reason(path), file=str(path))
    if path.suffix.lower() == ".csv":
        return read_csv_log(path, rf)
    from ..log import read_log  # type: ignore[attr-defined]
    data = read_log(path)
    if getattr(data, "truncated", False):
        # verdicts on the part before the damage would only say "the run ended early";
        # and a signal lost with the damaged part would be misreported as unknown
        ends = [float(s.t[-1]) for s in data.signals.values() if len(s.t)]
        readable = (f"; readable up to t = {max(ends):g} s" if ends else
                    "; no signal could be read")
        raise InputError("truncated or corrupt log: the file ends early or a chunk is "
                         f"damaged{readable}", file=str(path))
    units = {n: s.unit for n, s in data.signals.items()}
    types = {n: getattr(s, "type", "Real") for n, s in data.signals.items()}
    catalog = SignalCatalog({n: SignalInfo(n, _pint_or_blank(u), types[n])
                             for n, u in units.items()}, origin=f"the log {path.name}")
    issues = compare_metadata(data.metadata, rf)
    return RecordedRun(signals=data.signals, events=list(data.events),
                       status=str(getattr(data, "status", "ok")), catalog=catalog,
                       metadata=data.metadata, issues=issues,
                       parameters=parameter_catalog(data.metadata, rf, path))


def parameter_catalog(metadata: dict, rf: RequirementFile, path: Path) -> SignalCatalog:
    """Names a file's ``scenario.parameters`` may use with this log: the parameters the log
    records as set, and every parameter or input of the file's system (a parameter the run
    left at its default is not recorded)."""
    names = {n: SignalInfo(n, "", causality="parameter")
             for n in (metadata.get(META_PARAMETERS) or {})}
    try:
        from .signals import default_catalog
        system = default_catalog(rf.system)
        names.update({n: i for n, i in system.signals.items()
                      if i.causality in ("parameter", "input")})
    except (ToolError, InputError):
        pass   # the system cannot be read here: the recorded names must do
    return SignalCatalog(names, origin=f"the parameters of the log {path.name}")


def _missing_reason(path: Path) -> str:
    """Why ``path`` is not a readable file: missing, a folder, or under a non-folder."""
    if path.is_dir():
        return "this is a folder, not a log file"
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                return f"no such log file ('{parent}' is a file, not a folder)"
            break
    return "no such log file"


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
    """Every difference between the run the log records and the run the file describes:
    scenario, run settings, parameter values (empty if the log is a run of this file)."""
    issues, differs = compare_scenario(metadata, rf)
    issues += compare_run_settings(metadata, rf, skip=differs)
    issues += compare_parameters(metadata, rf)
    return issues


def compare_scenario(metadata: dict, rf: RequirementFile) -> tuple[list[str], set[str]]:
    """Differences between the log's scenario text and the file's scenario, and the names
    of the scenario fields that differ."""
    text = _scenario_text(metadata)
    if text is None:
        return ["the log records no scenario: it cannot be checked against the file"], set()
    from ..scenario import scenario_from_text
    try:
        logged = scenario_from_text(text, "<log scenario>")
    except InputError as exc:
        return [f"the log's scenario cannot be read: {exc}"], set()
    mine = rf.scenario
    issues, differs = [], set()
    for name in ("start", "duration", "step", "scheme", "seed"):
        a, b = getattr(logged, name), getattr(mine, name)
        if not _same(a, b):
            issues.append(f"scenario {name}: log {a!r}, file {b!r}")
            differs.add(name)
    if not _same(logged.initial_state, mine.initial_state, fill=0.0):
        issues.append(f"scenario initial_state: log {logged.initial_state}, file "
                      f"{mine.initial_state}")
    if logged.setpoint != mine.setpoint:
        issues.append(f"scenario setpoint: log {logged.setpoint.kind} {logged.setpoint.params}, "
                      f"file {mine.setpoint.kind} {mine.setpoint.params}")
    if logged.push != mine.push:
        issues.append(f"scenario push: log {_push_text(logged.push)}, "
                      f"file {_push_text(mine.push)}")
    if not _same(logged.parameters, mine.parameters):
        issues.append(f"scenario parameters: log {logged.parameters}, file {mine.parameters}")
    return issues, differs


#: run record field -> (scenario attribute, how the record's text is read)
_RUN_FIELDS = {"step_s": ("step", float), "start_s": ("start", float),
               "scheme": ("scheme", str), "seed": ("seed", int)}


def compare_run_settings(metadata: dict, rf: RequirementFile, skip: set[str] = frozenset()
                         ) -> list[str]:
    """The step, start, scheme and seed the master actually ran with (its ``run`` record;
    ``verify simulate --step``/``--scheme`` override the scenario text) against the file.
    Fields in ``skip`` were already reported as scenario differences."""
    record = metadata.get(META_RUN)
    if not record:
        return ["the log records no run settings (step, scheme, seed)"]
    sc = rf.scenario
    issues = []
    for key, (attr, read) in _RUN_FIELDS.items():
        if key not in record or attr in skip:
            continue
        try:
            logged = read(record[key])
        except ValueError:
            issues.append(f"run {attr}: the log's value {record[key]!r} cannot be read")
            continue
        if not _same(logged, getattr(sc, attr)):
            issues.append(f"run {attr}: log {logged!r} (as run), file {getattr(sc, attr)!r}")
    if "stop_s" in record and "duration" not in skip:
        try:
            stop = float(record["stop_s"])
        except ValueError:
            stop = None
        if stop is not None and not _same(stop, sc.stop):
            issues.append(f"run stop time: log {stop!r} s (as run), file {sc.stop!r} s")
    return issues


def _logged_value(text: str):
    """A value of the ``parameters`` record (``repr`` of the value the master set)."""
    if text in ("True", "False"):
        return text == "True"
    try:
        return float(text)
    except ValueError:
        return text


def _components(metadata: dict) -> list[str]:
    hashes = metadata.get("sha256") or {}
    comps = [c for c in hashes if c != "ssp"]
    if not comps:
        comps = sorted({k.partition(".")[0] for k in metadata.get(META_SIGNALS) or {}})
    return comps


_NOMINAL: dict[tuple, dict] = {}


def implied_parameters(rf: RequirementFile, components: list[str]
                       ) -> tuple[dict[str, tuple[Any, str]], dict[str, Any]]:
    """``(implied, default)``: the FMU parameter values (``component.variable`` -> value
    in the FMU's unit, with where it comes from) that the master sets for this file, and
    the values the FMUs hold when it sets nothing (their start values, built from the
    nominal vehicle and design). The master's own functions make both, so this is what a
    run of the file would record."""
    from ..master.run import model_parameters
    from ..scenario import scenario_parameters
    from .runs import vehicle_and_design

    key = tuple(components)
    if key not in _NOMINAL:   # the nominal design: once per process
        _NOMINAL[key] = {**_scenario_fmu_defaults(components), **model_parameters(components)}
    default = _NOMINAL[key]
    implied: dict[str, tuple[Any, str]] = {}
    vehicle, design = vehicle_and_design(rf)
    if vehicle is not None or design is not None:
        what = " and ".join(k for k, v in (("vehicle", vehicle), ("design", design)) if v)
        implied.update({k: (v, what) for k, v in
                        model_parameters(components, vehicle, design).items()})
    explicit = set(rf.scenario.parameters)
    for k, v in scenario_parameters(rf.scenario).items():
        if k.partition(".")[0] in components:
            implied[k] = (v, "scenario.parameters" if k in explicit else "scenario")
    return implied, default


def _scenario_fmu_defaults(components: list[str]) -> dict[str, Any]:
    """Start values of the Scenario FMU's parameters (``model_parameters`` leaves that FMU
    out: a run sets its parameters from the scenario). The SSP's parameter values hold
    them all, so a log records them all."""
    from ..fmubuild.builder import model_spec, resolve_vehicle
    from ..system.closed_loop import COMPONENTS
    out: dict[str, Any] = {}
    for inst, model in COMPONENTS.items():
        if model == "Scenario" and inst in components:
            for var in model_spec(model, resolve_vehicle(None)).variables:
                if var.causality == "parameter":
                    out[f"{inst}.{var.name}"] = var.start
    return out


def compare_parameters(metadata: dict, rf: RequirementFile) -> list[str]:
    """Each FMU parameter whose value in the log differs from the value the file implies.

    A parameter the run did not set is not in the log's ``parameters`` record: it held the
    FMU's start value, taken to be that of the nominal build (the ``sha256`` record
    identifies the FMUs)."""
    if META_PARAMETERS not in metadata:
        return ["the log records no parameter values: they cannot be checked against the file"]
    logged = {k: _logged_value(v) for k, v in metadata[META_PARAMETERS].items()}
    components = _components(metadata) or sorted({k.partition(".")[0] for k in logged})
    implied, default = implied_parameters(rf, components)
    issues = []
    for name in sorted(set(logged) | set(implied)):
        if name in logged:
            have, have_note = logged[name], ""
        elif name in default:
            have, have_note = default[name], " (not set by the run: the FMU's default)"
        else:
            continue   # not a parameter of these FMUs and not set: nothing ran differently
        if name in implied:
            want, origin = implied[name]
        elif name in default:
            want, origin = default[name], "default"
        else:
            issues.append(f"parameter {name}: log {_fmt(have)}, file does not set it")
            continue
        if not _same_value(have, want):
            issues.append(f"parameter {name}: log {_fmt(have)}{have_note}, file "
                          f"{_fmt(want)} ({origin})")
    return issues


def _same_value(a, b) -> bool:
    try:   # booleans as 0/1: an FMI Boolean and an Integer flag compare alike
        return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=1e-15)
    except (TypeError, ValueError):
        return a == b


def _fmt(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return f"{float(v):.12g}"
    return repr(v)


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


def _push_text(push) -> str:
    """A push as the file writes it: ``4 N at 1 s for 0.1 s`` (or ``none``)."""
    if push is None:
        return "none"
    return f"{push.force:g} N at {push.time:g} s for {push.duration:g} s"
