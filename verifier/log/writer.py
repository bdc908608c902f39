"""Streaming MCAP writer for co-simulation runs.

Encoding: **JSON messages described by a JSON Schema** (MCAP ``message_encoding="json"``,
``schema encoding="jsonschema"``), one channel per component (topic ``/plant``,
``/sensors``...), one message per communication point holding the simulation time ``t``
[s] and every output and input of that component. We chose JSON + JSON Schema because

* Foxglove, the ``mcap`` CLI and any language's standard library read it without generated
  code or a schema compiler (protobuf or flatbuffers would need both, ROS 2 messages need a
  ROS distribution);
* the schema is plain text inside the file, so a log is self-describing: every property
  carries its SI ``unit``, the FMI ``causality`` and the FMU's ``description`` as JSON Schema
  annotations, and types are exact (``number`` for Real, ``integer`` for Integer,
  ``boolean`` for Boolean);
* floats are written with Python's shortest round-trip ``repr``, so values read back are
  bit-identical to what the FMU returned (a non-finite value is written as ``null``);
* the size overhead of text is taken back by the per-chunk zstd compression.

Each value of a message belongs to the message's time ``t``: outputs are those at t, and an
input holds the value belonging to t, its source's output at t - also under Gauss-Seidel,
where a component consumes some inputs at t+h during the step from t (they appear in its
next message). So for every connection the destination's logged input equals the source's
logged output at the same ``t`` (the rule is in :mod:`verifier.master.graph`).

Messages are stamped with ``log_time = publish_time = round(t * 1e9)``, the simulation time
in nanoseconds, never the wall clock, so two runs with the same inputs and seed give the same
bytes. Everything that depends on the wall clock is in a single metadata record named
``wallclock`` written last with fixed-width fields, so it does not shift the offsets of the
rest of the file either: reruns differ only inside that record.

The file is written under ``<name>.partial`` and renamed when :meth:`LogWriter.close`
succeeds, so a killed process never leaves a file that looks complete. A run that fails
part-way still closes the log normally with the failure in the ``end`` record and an
``error`` event, giving a valid file with everything up to the failure. Chunks (256 KiB by
default) are compressed and written as the run goes, so memory does not grow with the run.
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from mcap.writer import CompressionType, Writer

from ..errors import ToolError

#: metadata record names
META_RUN = "run"
META_SCENARIO = "scenario"
META_SHA256 = "sha256"
META_VERSIONS = "versions"
META_PARAMETERS = "parameters"
META_SIGNALS = "signals"
META_END = "end"
META_WALLCLOCK = "wallclock"

EVENTS_TOPIC = "/events"
PROFILE = "balance-verifier"

_JSON_TYPES = {"Real": "number", "Integer": "integer", "Boolean": "boolean"}


@dataclass(frozen=True)
class Field:
    """One logged variable of a component."""

    name: str
    type: str = "Real"          #: Real | Integer | Boolean
    unit: str = ""
    description: str = ""
    causality: str = "output"   #: output | input | parameter | local


def component_schema(component: str, fields: list[Field]) -> dict:
    """JSON Schema (draft 2020-12) of the messages of ``component``'s channel."""
    props: dict[str, dict] = {"t": {"type": "number", "unit": "s",
                                    "description": "simulation time of the communication point"}}
    for f in fields:
        prop: dict[str, object] = {"type": _JSON_TYPES[f.type]}
        if f.type == "Real":
            prop = {"type": ["number", "null"]}  # null: the FMU returned a non-finite value
        if f.unit:
            prop["unit"] = f.unit
        if f.description:
            prop["description"] = f.description
        prop["causality"] = f.causality
        props[f.name] = prop
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": f"{component} communication point",
        "type": "object",
        "properties": props,
        "required": list(props),
        "additionalProperties": False,
    }


EVENT_SCHEMA = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "run event",
    "type": "object",
    "properties": {
        "t": {"type": "number", "unit": "s", "description": "simulation time"},
        "kind": {"type": "string",
                 "description": "fallen | error | discard | fatal | warning | info"},
        "component": {"type": "string"},
        "message": {"type": "string"},
    },
    "required": ["t", "kind", "component", "message"],
    "additionalProperties": False,
}


class Channel:
    """Encoder of one component's messages: a precompiled ``%`` template, no dict per step.

    ``fields`` must be ordered Reals first, then Integers, then Booleans; :meth:`write` takes
    the three value sequences in that order (the master's buffers).
    """

    def __init__(self, writer: "LogWriter", channel_id: int, fields: list[Field]):
        self._writer = writer
        self.id = channel_id
        self.fields = fields
        order = {"Real": 0, "Integer": 1, "Boolean": 2}
        if [order[f.type] for f in fields] != sorted(order[f.type] for f in fields):
            raise ValueError("fields must be ordered Real, Integer, Boolean")
        self.n_real = sum(f.type == "Real" for f in fields)
        self.n_int = sum(f.type == "Integer" for f in fields)
        self.n_bool = sum(f.type == "Boolean" for f in fields)
        parts = ['{"t":%r']
        for f in fields:
            spec = {"Real": "%r", "Integer": "%d", "Boolean": "%s"}[f.type]
            parts.append(f'{json.dumps(f.name)}:{spec}')
        self._template = ",".join(parts) + "}"
        self._slow = self._template.replace("%r", "%s", self.n_real + 1)
        self._names = [f.name for f in fields]
        self._add = writer._mcap.add_message

    def encode(self, t: float, reals, ints=(), bools=()) -> bytes:
        """JSON bytes of one message (``reals`` a list of floats, as ``ctypes_array[:]``)."""
        if bools:
            bools = [_JSON_BOOL[b != 0] for b in bools]
        # sum() is non-finite iff some value is (or the sum overflows: then the slow path
        # is taken needlessly but harmlessly)
        if reals and not math.isfinite(sum(reals)):
            values = ["null" if not math.isfinite(v) else repr(v) for v in reals]
            return (self._slow % (repr(t), *values, *ints, *bools)).encode()
        return (self._template % (t, *reals, *ints, *bools)).encode()

    def write(self, t: float, reals, ints=(), bools=()) -> None:
        ns = round(t * 1e9)
        self._add(self.id, ns, self.encode(t, reals, ints, bools), ns)


_JSON_BOOL = ("false", "true")


class LogWriter:
    """Write one run's log. Use as a context manager or call :meth:`close` in ``finally``."""

    def __init__(self, path: str | Path, *, chunk_size: int = 256 * 1024,
                 compression: str = "zstd"):
        self.path = Path(path)
        self.partial = self.path.with_name(self.path.name + ".partial")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._stream = open(self.partial, "wb")
        except OSError as exc:
            raise ToolError(f"cannot write log {self.path}: {exc.strerror}") from None
        comp = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4,
                "none": CompressionType.NONE}[compression]
        self._mcap = Writer(self._stream, chunk_size=chunk_size, compression=comp)
        self._mcap.start(profile=PROFILE)
        self._channels: dict[str, Channel] = {}
        self._events_id: int | None = None
        self._closed = False
        self._wall_start = time.time()
        self._perf_start = time.perf_counter()

    # -- records -------------------------------------------------------------------------
    def metadata(self, name: str, data: dict) -> None:
        """A metadata record; values are converted to text (JSON for non-strings)."""
        if name == META_WALLCLOCK:
            raise ValueError("the wallclock record is written by close()")
        self._mcap.add_metadata(name, {str(k): v if isinstance(v, str) else json.dumps(v)
                                       for k, v in data.items()})

    def channel(self, component: str, fields: list[Field]) -> Channel:
        schema = json.dumps(component_schema(component, fields), separators=(",", ":"))
        sid = self._mcap.register_schema(f"verifier.{component}", "jsonschema", schema.encode())
        cid = self._mcap.register_channel(f"/{component}", "json", sid,
                                          {"component": component})
        ch = Channel(self, cid, fields)
        self._channels[component] = ch
        return ch

    def event(self, t: float, kind: str, component: str = "", message: str = "") -> None:
        if self._events_id is None:
            sid = self._mcap.register_schema("verifier.event", "jsonschema",
                                             json.dumps(EVENT_SCHEMA, separators=(",", ":"))
                                             .encode())
            self._events_id = self._mcap.register_channel(EVENTS_TOPIC, "json", sid, {})
        ns = round(t * 1e9)
        data = json.dumps({"t": t, "kind": kind, "component": component, "message": message},
                          separators=(",", ":")).encode()
        self._mcap.add_message(self._events_id, ns, data, ns)

    def flush(self) -> None:
        self._mcap.flush()

    def close(self, end: dict | None = None) -> Path:
        """Write the ``end`` record, the ``wallclock`` record, the summary; rename into place."""
        if self._closed:
            return self.path
        self._closed = True
        try:
            if end is not None:
                self.metadata(META_END, end)
            self._mcap.add_metadata(META_WALLCLOCK, self._wallclock())
            self._mcap.finish()
            self._stream.close()
            os.replace(self.partial, self.path)
        except OSError as exc:
            raise ToolError(f"cannot write log {self.path}: {exc.strerror}") from None
        return self.path

    def discard(self) -> None:
        """Drop the partial file (bad input found before the run started)."""
        if not self._closed:
            self._closed = True
            self._stream.close()
            self.partial.unlink(missing_ok=True)

    def _wallclock(self) -> dict[str, str]:
        # fixed width: the record's length, hence every later offset, is the same each run
        def iso(ts: float) -> str:
            return datetime.fromtimestamp(ts, timezone.utc).strftime("%Y-%m-%dT%H:%M:%S.%fZ")
        elapsed = time.perf_counter() - self._perf_start
        return {"started_utc": iso(self._wall_start), "finished_utc": iso(time.time()),
                "elapsed_s": f"{min(elapsed, 1e9 - 1):020.9f}"}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
