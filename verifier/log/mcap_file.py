"""An MCAP file written chunk by chunk from prebuilt message records.

The ``mcap`` package's :class:`mcap.writer.Writer` frames each message in Python (one
``add_message`` call, index bookkeeping and a ``struct`` pack per message), which costs more
than the whole simulation step. The run log's messages have one fixed byte layout per channel
(:mod:`verifier.log.protobuf`), so a chunk's Message records are built at once
(:mod:`verifier.log.records`), and this module only adds what MCAP puts around them: the
Chunk record (compressed, CRC of the uncompressed records), one MessageIndex per channel and
chunk, and at the end the summary (schemas, channels, statistics, chunk and metadata
indexes, summary offsets) and the footer with its CRC. The Chunk and MessageIndex records
are packed here (their fixed fields with ``struct``, the bodies written as they are: the
``mcap`` package's record classes copy a chunk's data twice); every other record is
serialised by the ``mcap`` package's record classes. The file is checked against the
``mcap`` reader with CRC validation in ``tests/test_log_mcap.py``.

Chunk compression: ``lz4`` (an LZ4 frame, as the ``mcap`` package writes it), ``zstd`` or
none (``""``), all three read by Foxglove and the ``mcap`` readers. Measured on the closed
loop's 30 s log (README, benchmark section), per 1 ms step: lz4 0.8 us of CPU for a
compression ratio of 1.69, zstd level 1 1.7 us for 2.04, level -3 1.05 us for 1.79; the
doubles' low mantissa bytes are noise to any compressor, so a stronger one buys little file
for much CPU.
"""

from __future__ import annotations

import struct
import zlib

import numpy as np
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (Channel, ChunkIndex, DataEnd, Footer, Header, Metadata,
                          MetadataIndex, Schema, Statistics, SummaryOffset)

MAGIC = b"\x89MCAP0\r\n"
#: Message record header: opcode u8, record length u64, channel id u16, sequence u32,
#: log_time u64, publish_time u64 (little endian, no padding)
MESSAGE_HEADER = np.dtype([("op", "u1"), ("length", "<u8"), ("channel", "<u2"),
                           ("sequence", "<u4"), ("log_time", "<u8"), ("publish_time", "<u8")])
_MSG_HEAD = struct.Struct("<BQHIQQ")
#: Chunk record up to its compression name: opcode, record length, message start and end
#: time, uncompressed size, uncompressed CRC, length of the compression name
_CHUNK_HEAD = struct.Struct("<BQQQQII")
#: MessageIndex record up to its entries: opcode, record length, channel id, entries' length
INDEX_HEAD = struct.Struct("<BQHI")
_U64 = struct.Struct("<Q")
COMPRESSIONS = ("lz4", "zstd", "")


def message_record(channel: int, sequence: int, log_time: int, data: bytes) -> bytes:
    """One Message record (for the few messages not built in bulk, such as events)."""
    return _MSG_HEAD.pack(Opcode.MESSAGE, 22 + len(data), channel, sequence, log_time,
                          log_time) + data


def message_indexes(indexes: dict[int, tuple[np.ndarray, np.ndarray]]) -> tuple[bytes, dict]:
    """The MessageIndex records of a chunk, channels in id order, and each one's position
    in them. ``indexes``: channel id -> (log times, record offsets in the chunk)."""
    parts, offsets, pos = [], {}, 0
    for cid in sorted(indexes):
        times, offs = indexes[cid]
        pairs = np.empty((len(times), 2), dtype="<u8")
        pairs[:, 0] = times
        pairs[:, 1] = offs
        body = pairs.tobytes()
        head = INDEX_HEAD.pack(Opcode.MESSAGE_INDEX, 2 + 4 + len(body), cid, len(body))
        offsets[cid] = pos
        parts += [head, body]
        pos += len(head) + len(body)
    return b"".join(parts), offsets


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
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._stats = Statistics(message_count=0, schema_count=0, channel_count=0,
                                 attachment_count=0, metadata_count=0, chunk_count=0,
                                 message_start_time=0, message_end_time=0,
                                 channel_message_counts={})

    @property
    def position(self) -> int:
        return self._pos

    def _out(self, data) -> None:
        self._stream.write(data)
        self._pos += len(data)

    def _record(self, record) -> bytes:
        b = RecordBuilder()
        record.write(b)
        return b.end()

    def start(self, profile: str, library: str) -> None:
        """Writes the MCAP magic and the header record (``profile``, ``library``)."""
        self._out(MAGIC)
        self._out(self._record(Header(profile=profile, library=library)))

    def schema(self, name: str, encoding: str, data: bytes) -> int:
        """Writes a schema record; returns its id (from 1)."""
        s = Schema(id=len(self._schemas) + 1, name=name, encoding=encoding, data=data)
        self._schemas.append(s)
        self._out(self._record(s))
        return s.id

    def channel(self, topic: str, message_encoding: str, schema_id: int,
                metadata: dict[str, str]) -> int:
        """Writes a channel record on ``topic`` with the schema ``schema_id``; returns its id
        (from 1)."""
        c = Channel(id=len(self._channels) + 1, topic=topic,
                    message_encoding=message_encoding, schema_id=schema_id,
                    metadata=dict(metadata))
        self._channels.append(c)
        self._stats.channel_message_counts[c.id] = 0
        self._out(self._record(c))
        return c.id

    def metadata(self, name: str, data: dict[str, str]) -> None:
        """Writes a metadata record ``name`` with string ``data`` and indexes it for the
        summary."""
        offset = self._pos
        rec = self._record(Metadata(name=name, metadata=data))
        self._out(rec)
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=len(rec), name=name))
        self._stats.metadata_count += 1

    def chunk(self, records, indexes: dict[int, tuple[np.ndarray, np.ndarray]]) -> None:
        """Write one chunk holding the Message ``records`` (bytes-like). ``indexes``: channel
        id -> (log times, offsets of the records inside ``records``), both uint64 arrays in
        record order; every message of the chunk must be in them."""
        indexes = {cid: ix for cid, ix in indexes.items() if len(ix[0])}
        if not indexes:
            return
        start = min(int(t.min()) for t, _ in indexes.values())
        end = max(int(t.max()) for t, _ in indexes.values())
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
        head = _CHUNK_HEAD.pack(Opcode.CHUNK, 8 + 8 + 8 + 4 + 4 + len(comp) + 8 + len(data),
                                start, end, len(raw), zlib.crc32(raw), len(comp))
        chunk_offset = self._pos
        self._out(head + comp + _U64.pack(len(data)))
        self._out(data)
        chunk_length = self._pos - chunk_offset
        index_offset = self._pos
        self._out(index)
        for cid, n in counts.items():
            self._stats.channel_message_counts[cid] += n
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=start, message_end_time=end, chunk_start_offset=chunk_offset,
            chunk_length=chunk_length,
            message_index_offsets={cid: index_offset + o
                                   for cid, o in sorted(index_offsets.items())},
            message_index_length=len(index), compression=self._compression,
            compressed_size=len(data), uncompressed_size=len(raw)))
        st = self._stats
        if st.message_count == 0:
            st.message_start_time, st.message_end_time = start, end
        else:
            st.message_start_time = min(st.message_start_time, start)
            st.message_end_time = max(st.message_end_time, end)
        st.message_count += sum(counts.values())
        st.chunk_count += 1

    def finish(self) -> None:
        """Writes the data end, the summary (schemas, channels, statistics, indexes), its offsets
        and the footer; the file is complete after this."""
        # no data-section CRC (0 = not computed, as the mcap writer's default): it would
        # cover the wallclock record, so reruns would differ outside it; chunks and the
        # summary carry their own CRCs
        self._out(self._record(DataEnd(data_section_crc=0)))
        summary_start = self._pos
        body = bytearray()
        offsets: list[SummaryOffset] = []

        def group(opcode, records):
            if not records:
                return
            start = summary_start + len(body)
            for r in records:
                body.extend(self._record(r))
            offsets.append(SummaryOffset(group_opcode=opcode, group_start=start,
                                         group_length=summary_start + len(body) - start))

        self._stats.schema_count = len(self._schemas)
        self._stats.channel_count = len(self._channels)
        group(Opcode.SCHEMA, self._schemas)
        group(Opcode.CHANNEL, self._channels)
        group(Opcode.STATISTICS, [self._stats])
        group(Opcode.CHUNK_INDEX, self._chunk_indexes)
        group(Opcode.METADATA_INDEX, self._metadata_indexes)
        offset_start = summary_start + len(body)
        for o in offsets:
            body.extend(self._record(o))
        crc = zlib.crc32(bytes(body))
        crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, offset_start),
                         crc)
        self._stream.write(bytes(body))
        self._stream.write(self._record(Footer(summary_start=summary_start,
                                               summary_offset_start=offset_start,
                                               summary_crc=crc)))
        self._stream.write(MAGIC)
