"""An MCAP file written chunk by chunk from prebuilt message records.

The ``mcap`` package's :class:`mcap.writer.Writer` frames each message in Python (one
``add_message`` call, index bookkeeping and a ``struct`` pack per message), which costs more
than the whole simulation step. The run log's messages have one fixed byte layout per channel
(:mod:`verifier.log.protobuf`), so a chunk's Message records are built at once
(:mod:`verifier.log.records_c`, or :mod:`verifier.log.records` with NumPy), and this module
only adds what MCAP puts around them: the Chunk record (compressed, CRC of the uncompressed
records), one MessageIndex per channel and chunk, and at the end the summary (schemas,
channels, statistics, chunk and metadata indexes, summary offsets) and the footer with its CRC.
The records are serialised by :mod:`verifier.log.mcap_records` (checked byte for byte against
the ``mcap`` package's record classes); a chunk's compressed data is written as it is, not
copied into a record first. The files are checked against the ``mcap`` reader with CRC
validation in ``tests/test_log_mcap.py``.

Chunk compression: ``lz4`` (an LZ4 frame, as the ``mcap`` package writes it), ``zstd`` or
none (``""``), all three read by Foxglove and the ``mcap`` readers. Measured on the closed
loop's 30 s log (README, benchmark section), per 1 ms step: lz4 0.8 us of CPU for a
compression ratio of 1.69, zstd level 1 1.7 us for 2.04, level -3 1.05 us for 1.79; the
doubles' low mantissa bytes are noise to any compressor, so a stronger one buys little file
for much CPU.
"""

from __future__ import annotations

import struct
import sys
import zlib
from array import array

from . import mcap_records as rec

MAGIC = b"\x89MCAP0\r\n"
#: Message record header: opcode u8, record length u64, channel id u16, sequence u32,
#: log_time u64, publish_time u64 (little endian, no padding)
_MSG_HEAD = struct.Struct("<BQHIQQ")
MESSAGE_HEADER_SIZE = _MSG_HEAD.size
#: byte offset of each header field
MESSAGE_OFFSETS = {"op": 0, "length": 1, "channel": 9, "sequence": 11, "log_time": 15,
                   "publish_time": 23}
_MESSAGE_FIELDS = [("op", "u1"), ("length", "<u8"), ("channel", "<u2"), ("sequence", "<u4"),
                   ("log_time", "<u8"), ("publish_time", "<u8")]
#: Chunk record up to its compression name: opcode, record length, message start and end
#: time, uncompressed size, uncompressed CRC, length of the compression name
_CHUNK_HEAD = struct.Struct("<BQQQQII")
#: MessageIndex record up to its entries: opcode, record length, channel id, entries' length
INDEX_HEAD = struct.Struct("<BQHI")
_U64 = struct.Struct("<Q")
COMPRESSIONS = ("lz4", "zstd", "")


def message_record(channel: int, sequence: int, log_time: int, data: bytes) -> bytes:
    """One Message record (for the few messages not built in bulk, such as events)."""
    return _MSG_HEAD.pack(rec.MESSAGE, 22 + len(data), channel, sequence, log_time,
                          log_time) + data


def message_header_dtype():
    """The Message record header as a NumPy structured dtype (for the NumPy record fill)."""
    import numpy as np

    return np.dtype(_MESSAGE_FIELDS)


def message_indexes(indexes: dict) -> tuple[bytes, dict]:
    """The MessageIndex records of a chunk, channels in id order, and each one's position
    in them. ``indexes``: channel id -> (log times, record offsets in the chunk), sequences
    of unsigned integers."""
    parts, offsets, pos = [], {}, 0
    for cid in sorted(indexes):
        times, offs = indexes[cid]
        pairs = array("Q", bytes(16 * len(times)))
        pairs[0::2] = array("Q", times)
        pairs[1::2] = array("Q", offs)
        if sys.byteorder == "big":   # the records are little-endian
            pairs.byteswap()
        body = pairs.tobytes()
        head = INDEX_HEAD.pack(rec.MESSAGE_INDEX, 2 + 4 + len(body), cid, len(body))
        offsets[cid] = pos
        parts += [head, body]
        pos += len(head) + len(body)
    return b"".join(parts), offsets


class KeptIndex:
    """The MessageIndex records of a full chunk whose record offsets are the same every chunk
    (``cap`` points of the channels ``ids`` whose records start at ``offsets`` inside a point's
    ``step`` bytes): built once, only the log times written for each chunk. Native byte
    order, so little-endian hosts only, as the compiled record fill (``records.c``)."""

    def __init__(self, ids, offsets, cap: int, step: int):
        body = 16 * cap
        self.buf, self.positions, at = bytearray(), {}, []
        for cid, base in sorted(zip(ids, offsets)):
            self.positions[cid] = len(self.buf)
            self.buf += INDEX_HEAD.pack(rec.MESSAGE_INDEX, 2 + 4 + body, cid, body)
            pairs = array("Q", bytes(body))
            pairs[1::2] = array("Q", range(base, base + cap * step, step))
            at.append(len(self.buf))
            self.buf += pairs.tobytes()
        self._times = [memoryview(self.buf)[o:o + body].cast("Q")[0::2] for o in at]

    def with_times(self, ns) -> tuple[bytearray, dict[int, int]]:
        """The records with log times ``ns`` (a buffer of ``cap`` unsigned 64-bit integers),
        and each channel's record position in them."""
        times = memoryview(ns).cast("B").cast("Q")
        for v in self._times:
            v[:] = times
        return self.buf, self.positions


def compressor(compression: str, level: int | None = None):
    """``compress(data) -> bytes`` for the chunk ``compression`` (None for none)."""
    if compression == "lz4":
        import lz4.frame
        return lz4.frame.compress
    if compression == "zstd":
        import zstandard
        return zstandard.ZstdCompressor(level=1 if level is None else level).compress
    if compression == "":
        return None
    raise ValueError(f"unsupported chunk compression {compression!r}")


class McapFile:
    """Writes an MCAP file to the binary ``stream``: :meth:`start`, then schemas, channels,
    metadata and chunks in any order (a channel before its messages), then :meth:`finish`.
    ``compression``: ``lz4``, ``zstd`` (at ``level``, default 1) or ``""``."""

    def __init__(self, stream, compression: str = "lz4", level: int | None = None):
        self._stream = stream
        self._compression = compression
        self._compress = compressor(compression, level)
        self._pos = 0
        self._schemas: list[bytes] = []            #: records, repeated in the summary
        self._channels: list[bytes] = []
        self._chunk_indexes: list[bytes] = []
        self._metadata_indexes: list[bytes] = []
        self._counts: dict[int, int] = {}          #: channel id -> messages
        self._chunks = 0
        self._times: tuple[int, int] | None = None   #: first and last message time

    @property
    def position(self) -> int:
        return self._pos

    def _out(self, data) -> None:
        self._stream.write(data)
        self._pos += len(data)

    def start(self, profile: str, library: str) -> None:
        """Writes the MCAP magic and the header record (``profile``, ``library``)."""
        self._out(MAGIC)
        self._out(rec.header(profile, library))

    def schema(self, name: str, encoding: str, data: bytes) -> int:
        """Writes a schema record; returns its id (from 1)."""
        sid = len(self._schemas) + 1
        self._schemas.append(rec.schema(sid, name, encoding, data))
        self._out(self._schemas[-1])
        return sid

    def channel(self, topic: str, message_encoding: str, schema_id: int,
                metadata: dict[str, str]) -> int:
        """Writes a channel record on ``topic`` with the schema ``schema_id``; returns its id
        (from 1)."""
        cid = len(self._channels) + 1
        self._channels.append(rec.channel(cid, schema_id, topic, message_encoding,
                                          dict(metadata)))
        self._counts[cid] = 0
        self._out(self._channels[-1])
        return cid

    def metadata(self, name: str, data: dict[str, str]) -> None:
        """Writes a metadata record ``name`` with string ``data`` and indexes it for the
        summary."""
        offset = self._pos
        record = rec.metadata(name, data)
        self._out(record)
        self._metadata_indexes.append(rec.metadata_index(offset, len(record), name))

    def chunk(self, records, indexes: dict) -> None:
        """Write one chunk holding the Message ``records`` (bytes-like). ``indexes``: channel
        id -> (log times, offsets of the records inside ``records``), both sequences of
        unsigned integers in record order; every message of the chunk must be in them."""
        indexes = {cid: ix for cid, ix in indexes.items() if len(ix[0])}
        if not indexes:
            return
        start = min(int(min(t)) for t, _ in indexes.values())
        end = max(int(max(t)) for t, _ in indexes.values())
        body, offsets = message_indexes(indexes)
        self.write_chunk(records, start, end, body, offsets,
                         {cid: len(t) for cid, (t, _) in indexes.items()})

    def write_chunk(self, records, start: int, end: int, index, index_offsets: dict[int, int],
                    counts: dict[int, int]) -> None:
        """Write one chunk of the Message ``records`` (bytes-like) with log times ``start``
        to ``end``, followed by its MessageIndex records ``index`` (bytes-like, built by
        :func:`message_indexes` or in the same layout), ``index_offsets`` giving each
        channel's record position inside ``index`` and ``counts`` its number of messages."""
        raw = memoryview(records).cast("B")
        data = self._compress(raw) if self._compress is not None else raw
        comp = self._compression.encode()
        head = _CHUNK_HEAD.pack(rec.CHUNK, 8 + 8 + 8 + 4 + 4 + len(comp) + 8 + len(data),
                                start, end, len(raw), zlib.crc32(raw), len(comp))
        chunk_offset = self._pos
        self._out(head + comp + _U64.pack(len(data)))
        self._out(data)
        chunk_length = self._pos - chunk_offset
        index_offset = self._pos
        self._out(index)
        for cid, n in counts.items():
            self._counts[cid] += n
        self._chunk_indexes.append(rec.chunk_index(
            start, end, chunk_offset, chunk_length,
            {cid: index_offset + o for cid, o in sorted(index_offsets.items())}, len(index),
            self._compression, len(data), len(raw)))
        self._chunks += 1
        t = self._times
        self._times = (start, end) if t is None else (min(t[0], start), max(t[1], end))

    def finish(self) -> None:
        """Writes the data end, the summary (schemas, channels, statistics, indexes), its offsets
        and the footer; the file is complete after this."""
        # no data-section CRC (0 = not computed, as the mcap writer's default): it would
        # cover the wallclock record, so reruns would differ outside it; chunks and the
        # summary carry their own CRCs
        self._out(rec.data_end(0))
        summary_start = self._pos
        body = bytearray()
        offsets: list[bytes] = []
        start, end = self._times or (0, 0)
        stats = rec.statistics(sum(self._counts.values()), len(self._schemas),
                               len(self._channels), 0, len(self._metadata_indexes),
                               self._chunks, start, end, self._counts)
        for opcode, records in ((rec.SCHEMA, self._schemas), (rec.CHANNEL, self._channels),
                                (rec.STATISTICS, [stats]),
                                (rec.CHUNK_INDEX, self._chunk_indexes),
                                (rec.METADATA_INDEX, self._metadata_indexes)):
            if records:
                group = summary_start + len(body)
                for r in records:
                    body += r
                offsets.append(rec.summary_offset(opcode, group,
                                                  summary_start + len(body) - group))
        offset_start = summary_start + len(body)
        for o in offsets:
            body += o
        # the summary CRC covers the summary and the footer up to the CRC itself
        footer = rec.footer(summary_start, offset_start, 0)
        crc = zlib.crc32(footer[:-4], zlib.crc32(body))
        self._stream.write(bytes(body))
        self._stream.write(rec.footer(summary_start, offset_start, crc))
        self._stream.write(MAGIC)
