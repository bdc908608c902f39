"""MCAP records other than messages, serialised as the MCAP specification lays them out.

Why not the ``mcap`` package's record classes: importing ``mcap.records`` (17 dataclasses)
costs about 40 ms of CPU, a third of what the log added to a whole ``verify simulate --log``
process, and the file needs only these few records, each a handful of little-endian fields.
Every function here is checked byte for byte against the ``mcap`` package's serialisation of
the same record (``tests/test_log_mcap_records.py``), and the files against its reader with
CRC validation (``tests/test_log_mcap.py``).

Layout (MCAP specification): a record is opcode u8, body length u64, body; strings are a u32
byte length and UTF-8 bytes, maps a u32 byte length and their entries, byte arrays a u32 (in
Schema) or u64 (in Chunk) length and the bytes.
"""

from __future__ import annotations

import struct

#: record opcodes of the MCAP specification
HEADER, FOOTER, SCHEMA, CHANNEL, MESSAGE, CHUNK, MESSAGE_INDEX, CHUNK_INDEX = range(1, 9)
STATISTICS, METADATA, METADATA_INDEX, SUMMARY_OFFSET, DATA_END = 0x0B, 0x0C, 0x0D, 0x0E, 0x0F

_HEAD = struct.Struct("<BQ")
_U16, _U32, _U64 = struct.Struct("<H"), struct.Struct("<I"), struct.Struct("<Q")


def _record(opcode: int, body: bytes) -> bytes:
    return _HEAD.pack(opcode, len(body)) + body


def _string(text: str) -> bytes:
    data = text.encode()
    return _U32.pack(len(data)) + data


def _string_map(items: dict[str, str]) -> bytes:
    body = b"".join(_string(k) + _string(v) for k, v in items.items())
    return _U32.pack(len(body)) + body


def header(profile: str, library: str) -> bytes:
    """The Header record."""
    return _record(HEADER, _string(profile) + _string(library))


def schema(schema_id: int, name: str, encoding: str, data: bytes) -> bytes:
    """A Schema record."""
    return _record(SCHEMA, _U16.pack(schema_id) + _string(name) + _string(encoding)
                   + _U32.pack(len(data)) + bytes(data))


def channel(channel_id: int, schema_id: int, topic: str, message_encoding: str,
            metadata: dict[str, str]) -> bytes:
    """A Channel record."""
    return _record(CHANNEL, struct.pack("<HH", channel_id, schema_id) + _string(topic)
                   + _string(message_encoding) + _string_map(metadata))


def metadata(name: str, data: dict[str, str]) -> bytes:
    """A Metadata record."""
    return _record(METADATA, _string(name) + _string_map(data))


def data_end(data_section_crc: int) -> bytes:
    """The DataEnd record."""
    return _record(DATA_END, _U32.pack(data_section_crc))


def statistics(message_count: int, schema_count: int, channel_count: int,
               attachment_count: int, metadata_count: int, chunk_count: int,
               message_start_time: int, message_end_time: int,
               channel_message_counts: dict[int, int]) -> bytes:
    """The Statistics record."""
    counts = b"".join(struct.pack("<HQ", c, n) for c, n in channel_message_counts.items())
    return _record(STATISTICS, struct.pack(
        "<QHIIIIQQI", message_count, schema_count, channel_count, attachment_count,
        metadata_count, chunk_count, message_start_time, message_end_time, len(counts))
        + counts)


def chunk_index(message_start_time: int, message_end_time: int, chunk_start_offset: int,
                chunk_length: int, message_index_offsets: dict[int, int],
                message_index_length: int, compression: str, compressed_size: int,
                uncompressed_size: int) -> bytes:
    """A ChunkIndex record."""
    offsets = b"".join(struct.pack("<HQ", c, o) for c, o in message_index_offsets.items())
    return _record(CHUNK_INDEX, struct.pack(
        "<QQQQI", message_start_time, message_end_time, chunk_start_offset, chunk_length,
        len(offsets)) + offsets + _U64.pack(message_index_length) + _string(compression)
        + struct.pack("<QQ", compressed_size, uncompressed_size))


def metadata_index(offset: int, length: int, name: str) -> bytes:
    """A MetadataIndex record."""
    return _record(METADATA_INDEX, struct.pack("<QQ", offset, length) + _string(name))


def summary_offset(group_opcode: int, group_start: int, group_length: int) -> bytes:
    """A SummaryOffset record."""
    return _record(SUMMARY_OFFSET, struct.pack("<BQQ", group_opcode, group_start,
                                               group_length))


def footer(summary_start: int, summary_offset_start: int, summary_crc: int) -> bytes:
    """The Footer record."""
    return _record(FOOTER, struct.pack("<QQI", summary_start, summary_offset_start,
                                       summary_crc))
