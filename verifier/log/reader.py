"""Read a run log back into numpy arrays per signal, with units, metadata and events.

Two encodings: the fixed-layout protobuf messages written since the bulk encoding
(:mod:`verifier.log.protobuf`; decoded with one ``frombuffer`` per channel, with a generic
protobuf decode for messages of any other layout) and the JSON messages with a JSON Schema
of earlier logs.

One sequential pass over the records (no reliance on the summary section), so a file cut
short by a killed process is still read up to its last complete chunk (``truncated=True``).
Chunk CRCs are checked. The independent ``mcap`` package reads the same files (tests).
"""

from __future__ import annotations

import io
import json
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.records import Channel, Footer, Metadata, Schema

from ..errors import InputError
from .data import Event, LogData, Signal
from .writer import EVENTS_TOPIC, LOG_TOPIC, META_END

_DTYPES = {"number": np.float64, "integer": np.int64, "boolean": np.bool_}


_OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK = 0x03, 0x04, 0x05, 0x06
_OP_METADATA, _OP_FOOTER = 0x0C, 0x02
_MAGIC = b"\x89MCAP0\r\n"
_HEAD = struct.Struct("<BQ")
_U16 = struct.Struct("<H")
_CHUNK = struct.Struct("<QQQII")  # start, end, uncompressed size, crc, compression length


class _Truncated(Exception):
    pass


def _parse(cls, data: bytes, start: int, end: int):
    return cls.read(ReadDataStream(io.BytesIO(data[start:end])))


def _chunk_records(data: bytes, start: int, end: int) -> bytes:
    _, _, size, crc, clen = _CHUNK.unpack_from(data, start)
    pos = start + _CHUNK.size
    compression = data[pos:pos + clen].decode()
    pos += clen
    (n,) = struct.unpack_from("<Q", data, pos)
    payload = data[pos + 8:pos + 8 + n]
    if compression == "zstd":
        import zstandard
        raw = zstandard.ZstdDecompressor().decompress(payload, max_output_size=size)
    elif compression == "lz4":
        import lz4.frame
        raw = lz4.frame.decompress(payload)
    elif compression == "":
        raw = payload
    else:
        raise McapError(f"unsupported chunk compression {compression!r}")
    if crc and zlib.crc32(raw) != crc:
        raise McapError("chunk CRC mismatch")
    return raw


def _records(data: bytes):
    """Records of an MCAP file held in memory. Messages (inside chunks) are yielded as
    ``(channel id, data)`` tuples, parsed with one ``struct`` call each; schema, channel and
    metadata records as mcap record objects; index and summary records are skipped. Parsing
    this way instead of with mcap's generic record reader makes reading a 30 s run several
    times faster. Raises :class:`_Truncated` where the file ends mid-record."""
    if not data.startswith(_MAGIC):
        raise McapError("not an MCAP file (bad magic)")
    pos, total = len(_MAGIC), len(data)
    while pos < total:
        if pos + 9 > total:
            raise _Truncated
        opcode, length = _HEAD.unpack_from(data, pos)
        body, nxt = pos + 9, pos + 9 + length
        if nxt > total:
            raise _Truncated
        if opcode == _OP_CHUNK:
            raw = _chunk_records(data, body, nxt)
            p, size = 0, len(raw)
            while p < size:
                op, ln = _HEAD.unpack_from(raw, p)
                b = p + 9
                if op == _OP_MESSAGE:
                    # channel_id u16, sequence u32, log_time u64, publish_time u64, data
                    yield _U16.unpack_from(raw, b)[0], raw[b + 22:b + ln]
                elif op == _OP_SCHEMA:
                    yield _parse(Schema, raw, b, b + ln)
                elif op == _OP_CHANNEL:
                    yield _parse(Channel, raw, b, b + ln)
                p = b + ln
        elif opcode == _OP_MESSAGE:
            yield _U16.unpack_from(data, body)[0], data[body + 22:nxt]
        elif opcode == _OP_SCHEMA:
            yield _parse(Schema, data, body, nxt)
        elif opcode == _OP_CHANNEL:
            yield _parse(Channel, data, body, nxt)
        elif opcode == _OP_METADATA:
            yield _parse(Metadata, data, body, nxt)
        elif opcode == _OP_FOOTER:
            yield Footer
            return
        pos = nxt
    raise _Truncated


def read_log(path: str | Path) -> LogData:
    """Read the MCAP log at ``path``.

    ``signals`` are keyed ``component.variable`` (``t`` arrays in s, values in the unit of
    the schema's ``unit`` annotation); ``metadata`` values that were JSON are returned as the
    text written (decode with ``json.loads`` where needed); ``status`` comes from the ``end``
    record.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError("no such log file", file=str(path))
    data = LogData()
    rec = _scan(path.read_bytes(), data, str(path))
    for cid, channel in rec.proto_channels.items():
        schema = rec.proto_schemas.get(channel.schema_id)
        if schema is None:
            continue
        component = channel.topic.lstrip("/")
        try:
            data.signals.update(_protobuf_signals(component, channel, schema, rec.columns[cid]))
        except (ValueError, KeyError, TypeError) as exc:
            raise InputError(f"channel {channel.topic}: undecodable protobuf messages: {exc}",
                             file=str(path)) from None
    for cid, (topic, names, props) in rec.channels.items():
        # one json.loads for the whole channel: much faster than one per message
        rows = json.loads(b"[" + b",".join(rec.columns[cid]) + b"]") if rec.columns[cid] else []
        if topic == EVENTS_TOPIC:
            data.events = [Event(r["t"], r["kind"], r.get("component", ""),
                                 r.get("message", "")) for r in rows]
        elif topic != LOG_TOPIC:    # LOG_TOPIC: the events again, for Foxglove's Log panel
            data.signals.update(_json_signals(topic.lstrip("/"), names, props, rows))
    end = data.metadata.get(META_END)
    if end and "status" in end:
        data.status = end["status"]
    return data


@dataclass
class _Records:
    """What a scan of the file found: schemas, channels and each channel's message data."""

    schemas: dict = field(default_factory=dict)          #: id -> JSON Schema
    proto_schemas: dict = field(default_factory=dict)    #: id -> protobuf Schema record
    channels: dict = field(default_factory=dict)         #: id -> (topic, names, properties)
    proto_channels: dict = field(default_factory=dict)   #: id -> protobuf Channel record
    columns: dict = field(default_factory=dict)          #: id -> [message data]


def _scan(raw: bytes, data: LogData, name: str) -> _Records:
    """Scan the records of the file's bytes: metadata into ``data``, the rest returned. A
    file that ends early or has a damaged chunk sets ``data.truncated``; one with nothing
    readable is an :class:`InputError`."""
    rec = _Records()
    try:
        for record in _records(raw):
            if isinstance(record, tuple):       # (channel id, message data)
                rec.columns[record[0]].append(record[1])
            elif isinstance(record, Schema):
                if record.encoding == "jsonschema":
                    rec.schemas[record.id] = json.loads(record.data)
                elif record.encoding == "protobuf":
                    rec.proto_schemas[record.id] = record
            elif isinstance(record, Channel):
                if record.id in rec.channels or record.id in rec.proto_channels:
                    continue  # repeated in the summary section
                rec.columns[record.id] = []
                if record.message_encoding == "protobuf":
                    rec.proto_channels[record.id] = record
                    continue
                props = rec.schemas.get(record.schema_id, {}).get("properties", {})
                rec.channels[record.id] = (record.topic, list(props), props)
            elif isinstance(record, Metadata):
                data.metadata[record.name] = dict(record.metadata)
    except _Truncated:
        data.truncated = True
    except (McapError, EOFError, ValueError, KeyError, struct.error) as exc:
        if not rec.channels and not data.metadata:
            raise InputError(f"not a readable MCAP log: {exc}", file=name) from None
        data.truncated = True
    return rec


def _json_signals(component: str, names: list[str], props: dict, rows: list[dict]) -> dict:
    """Signals of one JSON channel (logs written before the protobuf encoding): types and
    units from the channel's JSON Schema properties, ``t`` from each message."""
    # every message of a channel has the schema's keys in the schema's order
    table = list(zip(*[r.values() for r in rows])) if rows else [()] * len(names)
    keys = list(rows[0]) if rows else names
    cols = dict(zip(keys, table))
    t = np.array(cols.get("t", ()), dtype=np.float64)
    out = {}
    for name in names:
        if name == "t":
            continue
        prop = props[name]
        jtype = prop.get("type")
        if isinstance(jtype, list):
            jtype = next(x for x in jtype if x != "null")
        dtype = _DTYPES.get(jtype, np.float64)
        raw = cols.get(name, ())
        if dtype is np.float64:
            values = np.array([np.nan if v is None else v for v in raw], dtype=np.float64) \
                if None in raw else np.array(raw, dtype=np.float64)
        else:
            values = np.array(raw, dtype=dtype)
        ftype = {"number": "Real", "integer": "Integer", "boolean": "Boolean"}.get(jtype, "Real")
        out[f"{component}.{name}"] = Signal(t=t, values=values, unit=prop.get("unit", ""),
                                            description=prop.get("description", ""),
                                            type=ftype)
    return out


def _protobuf_signals(component: str, channel, schema, blobs: list[bytes]) -> dict:
    """Signals of one protobuf channel: names, units, descriptions from the channel's
    ``fields`` metadata, types and field numbers from the FileDescriptorSet."""
    from .protobuf import decode_fixed, schema_fields

    layout = schema_fields(schema.data, schema.name)
    if layout is None or not layout or layout[0][:2] != ("t", "Real"):
        raise ValueError(f"schema {schema.name} is not a message this tool writes")
    meta = json.loads(channel.metadata.get("fields", "[]"))
    by_field = {m.get("field", m.get("name")): m for m in meta}
    types = [ty for _, ty, _ in layout[1:]]
    numbers = [n for _, _, n in layout]
    arr = decode_fixed(blobs, types) if numbers == list(range(1, len(layout) + 1)) else None
    if arr is not None:
        cols = {"t": arr["t"], **{f"v{i}": arr[f"v{i}"] for i in range(len(types))}}
    else:
        cols = _generic_decode(schema, blobs, layout)
    t = np.array(cols["t"], dtype=np.float64)
    out = {}
    for i, (field, ty, _) in enumerate(layout[1:]):
        m = by_field.get(field, {})
        dtype = {"Real": np.float64, "Integer": np.int64, "Boolean": np.bool_}[ty]
        values = np.array(cols[f"v{i}"]).astype(dtype)
        out[f"{component}.{m.get('name', field)}"] = Signal(
            t=t, values=values, unit=m.get("unit", ""), description=m.get("description", ""),
            type=ty)
    return out


def _generic_decode(schema, blobs: list[bytes], layout) -> dict:
    """Columns ``t``, ``v0``... by the protobuf library, for messages that do not have the
    fixed layout (another writer may omit default values or order fields differently)."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    pool = descriptor_pool.DescriptorPool()
    for fd in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file:
        pool.Add(fd)
    cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))
    names = [name for name, _, _ in layout]
    rows = []
    for b in blobs:
        msg = cls.FromString(b)
        rows.append([getattr(msg, n) for n in names])
    table = list(zip(*rows)) if rows else [()] * len(names)
    return {("t" if i == 0 else f"v{i - 1}"): col for i, col in enumerate(table)}
