"""The reproducible-builds convention: ``SOURCE_DATE_EPOCH`` names the instant that outputs
show instead of the wall clock (the reports' date, the logs' time zero), so the same inputs
give byte-identical files. The one place that reads it."""

from __future__ import annotations

import os

SOURCE_DATE_EPOCH = "SOURCE_DATE_EPOCH"


def source_date_epoch() -> int | None:
    """``SOURCE_DATE_EPOCH`` [s since 1970 UTC], or None when unset."""
    raw = os.environ.get(SOURCE_DATE_EPOCH, "").strip()
    if not raw:
        return None
    try:
        return int(raw)
    except ValueError:
        from .errors import InputError
        raise InputError(f"{SOURCE_DATE_EPOCH} must be an integer number of seconds since "
                         f"1970-01-01 UTC, got {raw!r}") from None
