"""The tool's cache folder (compiled kernel, crash handler, default FMUs), one place for its
location so that every part that caches finds the same folder."""

from __future__ import annotations

import os
from pathlib import Path

CACHE_ENV = "XDG_CACHE_HOME"


def cache_root() -> Path:
    """``$XDG_CACHE_HOME/balance-verifier`` or ``~/.cache/balance-verifier``."""
    base = os.environ.get(CACHE_ENV, "").strip()
    return (Path(base) if base else Path.home() / ".cache") / "balance-verifier"
