"""Where a chunk's Message records lie in the kept buffer both record fills write into
(:mod:`verifier.log.records_c`, and :mod:`verifier.log.records`, the NumPy reference): one
record per channel and communication point, channels in their order, so every fill writes
the same bytes at the same places and the message index of a full chunk is the same every
chunk but for its times."""

from __future__ import annotations

from .mcap_file import KeptIndex


class ChunkLayout:
    """The records of up to ``cap`` points of ``channels`` (:class:`verifier.log.channel.
    Channel`): ``ids`` and ``offsets`` (each channel's record inside a point's ``step``
    bytes), and ``buf``, holding every record's constant bytes (its channel's template)."""

    def __init__(self, channels, cap: int):
        self.cap = cap
        self.ids = [ch.id for ch in channels]
        self.offsets, off = [], 0
        for ch in channels:
            self.offsets.append(off)
            off += ch.record_size
        self.step = off
        self._channels = channels
        self.buf = bytearray(b"".join(ch.template for ch in channels) * cap)
        self._index = None

    def _check_rows(self, rows: int) -> None:
        if not 0 < rows <= self.cap:
            raise ValueError(f"{rows} points for a chunk of {self.cap}")

    def full_index(self, ns) -> tuple[bytearray, dict[int, int]]:
        """The MessageIndex records of a full chunk (``cap`` points, its records first in the
        chunk) with log times ``ns`` (a buffer of ``cap`` unsigned 64-bit integers), and each
        channel's record position in them."""
        if self._index is None:
            self._index = KeptIndex(self.ids, self.offsets, self.cap, self.step)
        return self._index.with_times(ns)
