"""A chunk's Message records written by C (``records.c``): the log path of a run without NumPy.

The same records, byte for byte, as :class:`verifier.log.records.ChunkRecords` (the NumPy
reference, which the Python reference loop uses, so the test that compares the two loops'
logs compares the two fills too). Python lays out the records of one communication point once
(:class:`CChunkRecords`: the constant bytes in a kept buffer and one :class:`Op` per variable
part); each chunk is then a single ``vr_fill`` call that reads the master's chunk storage and
writes sequence, log and publish time, ``t`` and the values of every point, and returns the
points' log times for the message index.

Why: importing NumPy is some 50 ms, a sixth of a logged 30 s run's whole process (README,
benchmark section), and a run without observers of its points has no other use for it. The
library is compiled at first use and cached like the stepping kernel
(:mod:`verifier.fmubuild.cached_library`).
"""

from __future__ import annotations

import ctypes
from pathlib import Path

from .chunk_layout import ChunkLayout
from .mcap_file import MESSAGE_HEADER_SIZE, MESSAGE_OFFSETS

SOURCE = Path(__file__).with_name("records.c")
#: no fused multiply-add: t0 + k h rounds twice, as NumPy's does
EXTRA_FLAGS = ("-ffp-contract=off",)
#: op kinds of records.c
VR_F64, VR_I32, VR_BOOL, VR_SEQ, VR_STAMP, VR_T = range(6)
_KIND = {"Real": VR_F64, "Integer": VR_I32, "Boolean": VR_BOOL}
#: the master's chunk storage per type: ctypes element (Booleans as C ints, nonzero = true)
_SOURCE_TYPE = (ctypes.c_double, ctypes.c_int, ctypes.c_int)
_SOURCE_DTYPE = ("float64", "int32", "int32")
_LIB: list = []


class Op(ctypes.Structure):
    # one variable part of a point's records: ``dst`` its byte offset, ``slot`` the source
    # (channel * 3 + type) and ``col`` the byte offset of its column in a source row
    _fields_ = [("dst", ctypes.c_longlong), ("kind", ctypes.c_int), ("slot", ctypes.c_int),
                ("col", ctypes.c_longlong)]


def load():
    """The record library (built once per machine, loaded once per process)."""
    if not _LIB:
        from ..fmubuild.cached_library import cached_library

        lib = ctypes.CDLL(str(cached_library(SOURCE, "records", "vrecords", EXTRA_FLAGS)))
        lib.vr_fill.restype = None
        lib.vr_fill.argtypes = [ctypes.c_void_p, ctypes.c_longlong, ctypes.c_void_p,
                                ctypes.c_longlong, ctypes.c_void_p, ctypes.c_void_p,
                                ctypes.c_longlong, ctypes.c_longlong, ctypes.c_double,
                                ctypes.c_double, ctypes.c_ulonglong, ctypes.c_void_p]
        _LIB.append(lib)
    return _LIB[0]


def _source(obj, ncols: int, t: int, rows: int, what: str):
    """(address, bytes per row, object to keep alive) of one channel's value columns of type
    ``t``: the master's ctypes chunk storage as it is, anything else through NumPy (a C-ordered
    copy of the right type only when it is not one already)."""
    if ncols == 0:
        return 0, 0, None
    ct = _SOURCE_TYPE[t]
    if isinstance(obj, ctypes.Array):
        if obj._type_ is not ct or len(obj) < rows * ncols:
            raise ValueError(f"{what}: expected at least {rows} rows of {ncols} "
                             f"{ct.__name__}, got {len(obj)} {obj._type_.__name__}")
        return ctypes.addressof(obj), ncols * ctypes.sizeof(ct), obj
    import numpy as np

    # as the reference fill: Booleans judged nonzero on the values given, Integers wrapped
    # to 32 bits, before the C reads them as C ints
    arr = np.asarray(obj)
    if t == 2:
        arr = (arr != 0).astype(np.int32)
    elif t == 1 and arr.dtype != np.int32:
        arr = arr.astype(np.int32)
    arr = np.ascontiguousarray(arr, dtype=_SOURCE_DTYPE[t])
    if arr.ndim != 2 or arr.shape[1] != ncols or arr.shape[0] < rows:
        raise ValueError(f"{what}: expected at least {rows} rows of {ncols} columns, got "
                         f"shape {arr.shape}")
    return arr.ctypes.data, arr.strides[0], arr


class CChunkRecords(ChunkLayout):
    """The records of up to ``cap`` points of ``channels`` (:class:`verifier.log.channel.
    Channel`, fields ordered Real, Integer, Boolean), filled by ``records.c``."""

    def __init__(self, channels, cap: int):
        super().__init__(channels, cap)
        self._lib = load()
        ops = []
        for c, (ch, off) in enumerate(zip(channels, self.offsets)):
            ops.append(Op(off + MESSAGE_OFFSETS["sequence"], VR_SEQ, 0, 0))
            # log_time and publish_time are adjacent: one op writes both
            ops.append(Op(off + MESSAGE_OFFSETS["log_time"], VR_STAMP, 0, 0))
            payload = off + MESSAGE_HEADER_SIZE
            ops.append(Op(payload + ch.payload_offsets[0], VR_T, 0, 0))
            col = [0, 0, 0]
            for f, at in zip(ch.fields, ch.payload_offsets[1:]):
                t = ("Real", "Integer", "Boolean").index(f.type)
                ops.append(Op(payload + at, _KIND[f.type], 3 * c + t, col[t]))
                col[t] += ctypes.sizeof(_SOURCE_TYPE[t])
        self._ops = (Op * len(ops))(*ops)
        self._buf_c = (ctypes.c_char * len(self.buf)).from_buffer(self.buf)
        self._base = (ctypes.c_void_p * (3 * len(channels)))()
        self._stride = (ctypes.c_longlong * (3 * len(channels)))()
        self.ns = (ctypes.c_uint64 * cap)()
        self._ns_q = memoryview(self.ns).cast("B").cast("Q")   # the log times as a buffer

    def fill(self, k0: int, rows: int, t0: float, h: float, zero_ns: int, arrays):
        """Write points ``k0 .. k0+rows-1`` (t = t0 + k h, stamped ``zero_ns`` + round(t 1e9))
        with ``arrays``, per channel (reals, ints, bools) whose first ``rows`` rows are the
        points; returns the records' bytes and the points' log times (both valid until the
        next call)."""
        self._check_rows(rows)
        keep = []
        for c, (ch, cols) in enumerate(zip(self._channels, arrays)):
            for t, (obj, n) in enumerate(zip(cols, (ch.n_real, ch.n_int, ch.n_bool))):
                addr, stride, alive = _source(obj, n, t, rows, f"channel {ch.id}")
                self._base[3 * c + t], self._stride[3 * c + t] = addr, stride
                keep.append(alive)
        self._lib.vr_fill(self._buf_c, self.step, self._ops, len(self._ops), self._base,
                          self._stride, k0, rows, t0, h, zero_ns, self.ns)
        return memoryview(self.buf)[:rows * self.step], self._ns_q[:rows]
