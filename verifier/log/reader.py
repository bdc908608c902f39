"""Read a run log back into numpy arrays per signal, with units, metadata and events.

One sequential pass over the records (no reliance on the summary section), so a file cut
short by a killed process is still read up to its last complete chunk (``truncated=True``).
"""

from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np
from mcap.exceptions import McapError
from mcap.records import Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from ..errors import InputError
from .data import Event, LogData, Signal
from .writer import EVENTS_TOPIC, META_END

_DTYPES = {"number": np.float64, "integer": np.int64, "boolean": np.bool_}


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
    schemas: dict[int, dict] = {}
    channels: dict[int, tuple[str, list[str], dict]] = {}
    columns: dict[int, list] = {}
    with open(path, "rb") as f:
        reader = StreamReader(f, validate_crcs=True)
        try:
            for record in reader.records:
                if isinstance(record, Message):
                    columns[record.channel_id].append(record.data)
                elif isinstance(record, Schema):
                    if record.encoding == "jsonschema":
                        schemas[record.id] = json.loads(record.data)
                elif isinstance(record, Channel):
                    if record.id in channels:
                        continue  # repeated in the summary section
                    schema = schemas.get(record.schema_id, {})
                    props = schema.get("properties", {})
                    channels[record.id] = (record.topic, list(props), props)
                    columns[record.id] = []
                elif isinstance(record, Metadata):
                    data.metadata[record.name] = dict(record.metadata)
                elif isinstance(record, Footer):
                    break
            else:
                data.truncated = True
        except (McapError, EOFError, ValueError, KeyError, struct.error) as exc:
            if not channels and not data.metadata:
                raise InputError(f"not a readable MCAP log: {exc}", file=str(path)) from None
            data.truncated = True

    for cid, (topic, names, props) in channels.items():
        rows = [json.loads(m) for m in columns[cid]]
        if topic == EVENTS_TOPIC:
            data.events = [Event(r["t"], r["kind"], r.get("component", ""),
                                 r.get("message", "")) for r in rows]
            continue
        component = topic.lstrip("/")
        t = np.array([r["t"] for r in rows], dtype=np.float64)
        for name in names:
            if name == "t":
                continue
            prop = props[name]
            jtype = prop.get("type")
            if isinstance(jtype, list):
                jtype = next(x for x in jtype if x != "null")
            dtype = _DTYPES.get(jtype, np.float64)
            raw = [r[name] for r in rows]
            if dtype is np.float64:
                values = np.array([np.nan if v is None else v for v in raw], dtype=np.float64)
            else:
                values = np.array(raw, dtype=dtype)
            ftype = {"number": "Real", "integer": "Integer", "boolean": "Boolean"}.get(jtype,
                                                                                      "Real")
            data.signals[f"{component}.{name}"] = Signal(
                t=t, values=values, unit=prop.get("unit", ""),
                description=prop.get("description", ""), type=ftype)
    end = data.metadata.get(META_END)
    if end and "status" in end:
        data.status = end["status"]
    return data
