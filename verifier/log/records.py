"""A chunk's Message records in their byte layout, built once and refilled chunk by chunk, with
NumPy: the reference fill, which the Python reference loop's logs use (the compiled kernel's
use :mod:`verifier.log.records_c`, which writes the same bytes without NumPy).

Per communication point the chunk holds one Message record per channel, in the channels'
order, each with the fixed layout of its channel (:mod:`verifier.log.protobuf`: MCAP message
header, then the protobuf fields with their tags). The constant bytes - opcode, record
length, channel id, protobuf tags - are written once, when the buffer for a whole chunk of
points is made; each chunk then writes only the variable parts, through NumPy views of the
buffer that stride over the points: sequence, log_time and publish_time, ``t`` and the value
columns. Fields of one type that follow each other at a constant distance (a double and its
one-byte tag: 9 bytes) are one two-dimensional view, so a column block of the master's chunk
array is one assignment: about five per channel and chunk whatever the number of fields.

Why: the structured-array version before this one made one NumPy call per field, channel
and chunk (about 1 us per 1 ms step of the closed loop, as much as everything else in the
log apart from compression). The message index of a full chunk is kept as well: its record
offsets are the same every chunk, only the times change.
"""

from __future__ import annotations

import ctypes

import numpy as np

from .chunk_layout import ChunkLayout
from .mcap_file import MESSAGE_HEADER_SIZE

_HEAD = MESSAGE_HEADER_SIZE
_DTYPES = (np.float64, np.int32, np.int32)   # the master's chunk storage: Booleans as C ints


def _rows(obj, ncols: int, t: int) -> np.ndarray:
    # a channel's columns of one type as a 2-D array: the master's ctypes chunk storage
    # (flat, rows of ncols) viewed, an array as it is
    if isinstance(obj, ctypes.Array):
        return np.frombuffer(obj, dtype=_DTYPES[t]).reshape(-1, ncols) if ncols else \
            np.zeros((len(obj), 0), _DTYPES[t])
    return np.asarray(obj)


def _runs(offsets: list[int]) -> list[tuple[int, int, int]]:
    """(first index, end index, stride) of the maximal runs of ``offsets`` at a constant
    distance (a run of one has stride 0)."""
    runs, i, n = [], 0, len(offsets)
    while i < n:
        j, stride = i + 1, 0
        if j < n:
            stride = offsets[j] - offsets[i]
            while j < n and offsets[j] - offsets[j - 1] == stride:
                j += 1
        runs.append((i, j, stride))
        i = j
    return runs


class ChunkRecords(ChunkLayout):
    """The records of up to ``cap`` points of ``channels`` (:class:`verifier.log.channel.
    Channel`, whose fields are ordered Real, Integer, Boolean)."""

    def __init__(self, channels, cap: int):
        super().__init__(channels, cap)
        self._views = [self._channel_views(ch, base) for ch, base in zip(channels, self.offsets)]

    def _view(self, offset: int, dtype: str, shape: tuple, strides: tuple) -> np.ndarray:
        return np.ndarray(shape, dtype=dtype, buffer=self.buf, offset=offset, strides=strides)

    def _channel_views(self, ch, base: int):
        head, msg = ch.dtype.fields["head"][0], ch.dtype.fields["msg"][0]
        step, cap = self.step, self.cap
        seq = self._view(base + head.fields["sequence"][1], "<u4", (cap,), (step,))
        # log_time and publish_time are adjacent: one (cap, 2) view takes both
        times = self._view(base + head.fields["log_time"][1], "<u8", (cap, 2), (step, 8))
        t = self._view(base + _HEAD + msg.fields["t"][1], "<f8", (cap,), (step,))
        blocks = []
        first = 0
        for kind, n in ((0, ch.n_real), (1, ch.n_int), (2, ch.n_bool)):
            fmt = msg.fields[f"v{first}"][0].str if n else ""
            offs = [msg.fields[f"v{first + j}"][1] for j in range(n)]
            for i, j, stride in _runs(offs):
                size = np.dtype(fmt).itemsize
                view = self._view(base + _HEAD + offs[i], fmt, (cap, j - i),
                                  (step, stride or size))
                blocks.append((view, kind, i, j))
            first += n
        return seq, times, t, blocks

    def fill(self, k0: int, rows: int, t0: float, h: float, zero_ns: int, arrays):
        """Write points ``k0 .. k0+rows-1`` (t = t0 + k h, stamped ``zero_ns`` + round(t 1e9))
        with ``arrays``, per channel (reals, ints, bools) whose first ``rows`` rows are the
        points; returns the records' bytes (valid until the next call) and the points' log
        times."""
        self._check_rows(rows)
        ks = np.arange(k0, k0 + rows, dtype=np.int64)
        t = t0 + ks.astype(np.float64) * h          # as the master's t0 + k * h
        # time zero + round(t * 1e9), ties to even (as Python's round)
        ns = np.rint(t * 1e9).astype(np.uint64) + np.uint64(zero_ns)
        for (seq, times, tv, blocks), cols, ch in zip(self._views, arrays, self._channels):
            seq[:rows] = ks
            times[:rows] = ns[:, None]
            tv[:rows] = t
            cols = [_rows(c, n, i) for i, (c, n) in
                    enumerate(zip(cols, (ch.n_real, ch.n_int, ch.n_bool)))]
            for view, kind, i, j in blocks:
                src = cols[kind][:rows, i:j]
                view[:rows] = src != 0 if kind == 2 else src
        return memoryview(self.buf)[:rows * self.step], ns
