"""What a report says about the run it judges: when, where, with what.

Two parts, kept apart as the log keeps its wall-clock record apart:

- :func:`run_metadata` (deterministic, the same on every rerun): tool version, the git
  commit of the requirement file when it is in a repository (and whether the file differs
  from that commit), the SHA-256 of every FMU and of the SSP as the log records them, the
  design inputs and the controller gains under test (K of u = -K (x^ - x_ref)).
- :func:`wallclock` (changes with each run): the date (ISO 8601, UTC), the host name and
  the wall time of each run in seconds. With ``SOURCE_DATE_EPOCH`` set (the
  reproducible-builds convention) the date is that instant, the host is left out and the
  times are 0, so the reports of two reruns are byte-identical.
"""

from __future__ import annotations

import json
import math
import socket
import subprocess
from datetime import datetime, timezone
from pathlib import Path

from .. import __version__
from ..reproducible import SOURCE_DATE_EPOCH, source_date_epoch  # noqa: F401 (re-exported)


def wallclock(outcome, started: float | None = None) -> dict:
    """``{"timestamp", "hostname", "runs": {run name: wall time [s]}, "search": [s]}``
    (``search``: the capability search's runs together).

    ``started``: the POSIX time the verification started (default: now)."""
    epoch = source_date_epoch()
    runs: dict[str, float] = {}
    for run in [outcome.nominal, *outcome.sweep]:
        runs[run.name] = float(getattr(run, "wall_time", 0.0) or 0.0)
    search = 0.0
    if outcome.search is not None:
        search = float(sum(outcome.search.wall_times.values()))
    if epoch is not None:
        when = datetime.fromtimestamp(epoch, timezone.utc)
        return {"timestamp": when.strftime("%Y-%m-%dT%H:%M:%S"), "hostname": None,
                "runs": {k: 0.0 for k in runs}, "search": 0.0}
    when = datetime.fromtimestamp(started, timezone.utc) if started is not None \
        else datetime.now(timezone.utc)
    return {"timestamp": when.strftime("%Y-%m-%dT%H:%M:%S"), "hostname": socket.gethostname(),
            "runs": {k: round(v, 3) for k, v in runs.items()}, "search": round(search, 3)}


def git_commit(path: str | Path) -> dict | None:
    """``{"commit": sha, "modified": bool}`` of the last commit that touched ``path``, or
    None when it is not in a git work tree (or git is missing)."""
    p = Path(path).resolve()
    try:
        def git(*args):
            return subprocess.run(["git", "-C", str(p.parent), *args], capture_output=True,
                                  text=True, timeout=10)
        head = git("log", "-1", "--format=%H", "--", p.name)
        if head.returncode != 0 or not head.stdout.strip():
            return None
        status = git("status", "--porcelain", "--", p.name)
    except (OSError, subprocess.SubprocessError):
        return None
    return {"commit": head.stdout.strip(), "modified": bool(status.stdout.strip())}


def log_metadata(log: str | Path | None) -> dict[str, dict[str, str]]:
    """Metadata records of an MCAP log by name (empty when there is no readable log)."""
    if not log or not Path(log).is_file() or Path(log).suffix != ".mcap":
        return {}
    from mcap.reader import make_reader
    try:
        with open(log, "rb") as f:
            return {m.name: dict(m.metadata) for m in make_reader(f).iter_metadata()}
    except Exception:   # a damaged log is reported by the log reader, not here
        return {}


def _number(text: str):
    try:
        v = float(text)
    except (TypeError, ValueError):
        return text
    return v if math.isfinite(v) else text


#: unit of K_j: N.m per unit of state j (x_t, theta, x_t_dot, theta_dot)
_GAIN_UNITS = {"controller.K_1": "N.m/m", "controller.K_2": "N.m/rad",
               "controller.K_3": "N.m/(m/s)", "controller.K_4": "N.m/(rad/s)"}


def gains_under_test(meta: dict) -> dict[str, str]:
    """``controller.K_j`` the run used, as recorded in the log, with their units."""
    from ..log.writer import META_PARAMETERS
    params = meta.get(META_PARAMETERS) or {}
    out = {}
    for k, v in sorted(params.items()):
        if k in _GAIN_UNITS:
            x = _number(v)
            out[k] = f"{x:.6g} {_GAIN_UNITS[k]}" if isinstance(x, float) else str(v)
    return out


def design_inputs(rf) -> dict[str, str]:
    """The design inputs of the file (its ``design:`` block over the defaults), with units."""
    from ..design import DesignInputs
    from ..design.inputs import _KEYS, design_inputs_from_mapping

    d = DesignInputs() if not rf.design else design_inputs_from_mapping(
        rf.design, node=rf.node, path="design")
    out = {}
    for key, (fname, unit) in _KEYS.items():
        value = getattr(d, fname)
        if isinstance(unit, tuple):
            out[key] = ", ".join(f"{v:.6g} {u}" for v, u in zip(value, unit))
        else:
            out[key] = f"{value:.6g} {unit}"
    return out


def run_metadata(outcome) -> dict:
    """The deterministic part of a report's run metadata (see the module docstring)."""
    rf = outcome.rf
    from ..log.writer import META_SHA256
    meta = log_metadata(outcome.nominal.log)
    sha = meta.get(META_SHA256) or {}
    git = git_commit(rf.path) if Path(rf.path).is_file() else None
    out = {
        "tool_version": __version__,
        "git_commit": git["commit"] if git else None,
        "git_modified": git["modified"] if git else None,
        "fmu_sha256": {k: v for k, v in sorted(sha.items()) if k != "ssp"} or None,
        "ssp_sha256": sha.get("ssp"),
        "design_inputs": design_inputs(rf) if rf.system is None else None,
        "gains": gains_under_test(meta) or None,
    }
    return out


def dumps(d: dict) -> str:
    """``d`` as JSON with sorted keys (a stable text to compare)."""
    return json.dumps(d, sort_keys=True)
