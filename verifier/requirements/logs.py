"""Recorded runs as evaluation input: MCAP logs of our master (:mod:`.mcap_log`, with the
audit of their run manifest against the file, :mod:`.run_audit`) and CSV logs of other tools
(:mod:`.csv_log`)."""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError
from .csv_log import CsvSignal, read_csv_log
from .loader import RequirementFile
from .mcap_log import read_mcap_log
from .recorded import RecordedRun

__all__ = ["read_recorded", "RecordedRun", "CsvSignal"]


def read_recorded(path: str | Path, rf: RequirementFile) -> RecordedRun:
    """Read ``path`` (.mcap or .csv) for evaluating ``rf``."""
    path = Path(path)
    if not path.is_file():
        raise InputError(_missing_reason(path), file=str(path))
    if path.suffix.lower() == ".csv":
        return read_csv_log(path, rf)
    return read_mcap_log(path, rf)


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
