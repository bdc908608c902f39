"""Temporary folders of a run, cleaned on every exit.

A normal exit, an error, Ctrl-C and SIGTERM remove the folder in the run's ``finally``. A
process killed outright (SIGKILL, a crash) cannot; so each folder carries the pid of its
owner (``verifier-run-<pid>-*``), and the next run removes the folders whose owner is no
longer alive. Folders of live processes, of other users or without a pid are left alone.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
from pathlib import Path

RUN_PREFIX = "verifier-run-"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True       # someone else's process
    return True


def remove_stale(parent: str | Path, prefix: str = RUN_PREFIX) -> list[Path]:
    """Remove ``parent/<prefix><pid>-*`` folders of this user whose process is gone."""
    pattern = re.compile(re.escape(prefix) + r"(\d+)-")
    removed = []
    try:
        entries = list(os.scandir(parent))
    except OSError:
        return removed
    for entry in entries:
        m = pattern.match(entry.name)
        if not m or int(m.group(1)) == os.getpid():
            continue
        try:
            st = entry.stat(follow_symlinks=False)
        except OSError:
            continue
        if not entry.is_dir(follow_symlinks=False) or st.st_uid != os.getuid():
            continue
        if not _alive(int(m.group(1))):
            shutil.rmtree(entry.path, ignore_errors=True)
            removed.append(Path(entry.path))
    return removed


def run_dir(parent: str | Path | None = None, prefix: str = RUN_PREFIX) -> Path:
    """A new folder ``<prefix><pid>-XXXX`` in ``parent`` (default: the temp folder), after
    removing the stale ones left by killed processes."""
    parent = Path(parent) if parent is not None else Path(tempfile.gettempdir())
    remove_stale(parent, prefix)
    return Path(tempfile.mkdtemp(prefix=f"{prefix}{os.getpid()}-", dir=parent))
