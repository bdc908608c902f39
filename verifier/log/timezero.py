"""The time zero of a log: the date its messages are stamped from (log time = zero + t).

Deterministic, never the wall clock, so that the same inputs and seed give the same log bytes:
``SOURCE_DATE_EPOCH`` when set (the reproducible-builds convention, which also dates the
reports), else :data:`DEFAULT_TIME_ZERO`. See :mod:`verifier.log.writer`.
"""

from __future__ import annotations

from datetime import datetime, timezone

#: time zero of a log without SOURCE_DATE_EPOCH: 2000-01-01T00:00:00Z [s since 1970 UTC]
DEFAULT_TIME_ZERO = 946_684_800
#: latest time zero: 2100-01-01 [s]; with the latest stop time (verifier.scenario.MAX_STOP,
#: 1e10 s) the stamps stay inside unsigned 64-bit nanoseconds (1.8e10 s)
MAX_TIME_ZERO = 4_102_444_800


def time_zero() -> tuple[int, str]:
    """``(seconds since 1970 UTC, rule)`` of the time zero of a log written now:
    ``SOURCE_DATE_EPOCH`` when set, else :data:`DEFAULT_TIME_ZERO`."""
    from ..reproducible import SOURCE_DATE_EPOCH, source_date_epoch
    epoch = source_date_epoch()      # a malformed value is refused there, naming it
    if epoch is None:
        return DEFAULT_TIME_ZERO, "default"
    if not 0 <= epoch <= MAX_TIME_ZERO:
        from ..errors import InputError
        raise InputError(f"{SOURCE_DATE_EPOCH} must be between 0 and {MAX_TIME_ZERO} "
                         f"(2100-01-01) to date a log, got {epoch}", field=SOURCE_DATE_EPOCH)
    return epoch, SOURCE_DATE_EPOCH


def iso_date(seconds: int) -> str:
    """``seconds`` since 1970 as ISO 8601 UTC (``2000-01-01T00:00:00Z``)."""
    return datetime.fromtimestamp(seconds, timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
