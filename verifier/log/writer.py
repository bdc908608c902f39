"""Streaming MCAP writer for co-simulation runs.

Encoding: **protobuf messages with their FileDescriptorSet in the file** (MCAP
``message_encoding="protobuf"``, ``schema encoding="protobuf"``, Foxglove's native encoding),
one channel per component (topic ``/plant``, ``/sensors``...), one message per communication
point holding the simulation time ``t`` [s] and every output and input of that component,
with fixed-width field types so that every message of a channel has one byte layout
(:mod:`verifier.log.protobuf`). A chunk of communication points is encoded at once: the
master hands over its chunk storage and the Message records are written into a kept buffer in
their byte layout by one C call per chunk (:meth:`LogWriter.write_chunk`,
:mod:`verifier.log.records_c`; :mod:`verifier.log.records` does the same with a few strided
NumPy assignments per channel, the reference), framed into lz4-compressed MCAP chunks by
:mod:`verifier.log.mcap_file`.
Why: the earlier encoding, JSON text per message through the ``mcap`` writer's per-message
framing, cost 40 us per 1 ms step of the closed loop - thirty times the FMUs themselves; this
one about 1.5 us, half of what the loop's FMU calls cost (README, benchmark section).
Foxglove, the ``mcap`` CLI and ``mcap-protobuf-support`` decode the messages without
generated code; doubles are written as their IEEE bytes, so values (NaN and infinities
included) read back bit-exact.

Each channel's metadata holds ``component`` and ``fields``: a JSON list of the message's
fields (``t`` first) with the FMU variable ``name``, the protobuf ``field`` name, the FMI
``type``, the SI ``unit``, the FMI ``causality`` and the FMU's ``description``; the
``signals`` metadata record repeats every signal's unit. Logs written before this encoding
(JSON messages with a JSON Schema) are still read (:mod:`verifier.log.reader`). Events are
few and stay JSON with a JSON Schema on ``/events``, and are written again as Foxglove's
``foxglove.Log`` messages on ``/log`` so that Foxglove's Log panel lists them.

Each value of a message belongs to the message's time ``t``: outputs are those at t, and an
input holds the value belonging to t, its source's output at t - also under Gauss-Seidel,
where a component consumes some inputs at t+h during the step from t (they appear in its
next message). So for every connection the destination's logged input equals the source's
logged output at the same ``t`` (the rule is in :mod:`verifier.master.graph`).

Messages are stamped with ``log_time = publish_time = zero + round(t * 1e9)``: the
simulation time in nanoseconds after a **time zero**, a date that viewers such as Foxglove show
the run at (a log stamped from 0 shows as 1970), and their ``sequence`` is the communication
point's index k. The time zero is deterministic, never the wall clock, so two runs with the
same inputs and seed give the same bytes: ``SOURCE_DATE_EPOCH`` [s since 1970 UTC] when set
(the reproducible-builds convention, which also dates the reports), else 2000-01-01T00:00:00Z
(:mod:`verifier.log.timezero`). The ``time`` metadata record, written first, gives it
(``zero_ns``), so the simulation time is exact: ``t = (log_time - zero_ns) / 1e9``, and it is
also every message's ``t`` field. Logs without the record (earlier versions) are stamped from
0. Everything that depends on the wall clock (the run's date too) is in a single metadata
record named ``wallclock`` written last with fixed-width fields, so it does not shift the
offsets of the rest of the file either: reruns differ only inside that record.

The file is written under ``<name>.partial`` and renamed when :meth:`LogWriter.close`
succeeds, so a killed process never leaves a file that looks complete. A run that fails
part-way still closes the log normally with the failure in the ``end`` record and an
``error`` event, giving a valid file with everything up to the failure. Chunks (one per
chunk of the master, about 1000 points) are compressed and written as the run goes, so
memory does not grow with the run.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from ..errors import ToolError
from .channel import Channel
from .protobuf import file_descriptor_set, proto_names
from .timezero import iso_date, time_zero

# verifier.log.mcap_file (and lz4) is imported where a log is written: the master imports
# this module for its record names, and a run without a log needs neither

#: metadata record names
META_RUN = "run"
META_SCENARIO = "scenario"
META_SHA256 = "sha256"
META_VERSIONS = "versions"
META_PARAMETERS = "parameters"
META_SIGNALS = "signals"
META_END = "end"
META_WALLCLOCK = "wallclock"
META_TIME = "time"

EVENTS_TOPIC = "/events"
#: the events again as foxglove.Log messages, which Foxglove's Log panel lists
LOG_TOPIC = "/log"
PROFILE = "balance-verifier"

PACKAGE = "verifier"


@dataclass(frozen=True)
class Field:
    """One logged variable of a component."""

    name: str
    type: str = "Real"          #: Real | Integer | Boolean
    unit: str = ""
    description: str = ""
    causality: str = "output"   #: output | input | parameter | local


def channel_fields(fields: list[Field], proto: list[str]) -> str:
    """The ``fields`` channel metadata: JSON list, ``t`` first."""
    rows = [{"name": "t", "field": "t", "type": "Real", "unit": "s", "causality": "independent",
             "description": "simulation time of the communication point"}]
    for f, p in zip(fields, proto):
        rows.append({"name": f.name, "field": p, "type": f.type, "unit": f.unit,
                     "causality": f.causality, "description": f.description})
    return json.dumps(rows, separators=(",", ":"))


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


#: Foxglove's foxglove.Log message (JSON encoding): timestamp, level, message, name, file,
#: line; level 1 DEBUG, 2 INFO, 3 WARNING, 4 ERROR, 5 FATAL
FOXGLOVE_LOG_SCHEMA = {
    "title": "foxglove.Log",
    "description": "A log message (the run's events)",
    "type": "object",
    "properties": {
        "timestamp": {"type": "object", "title": "time",
                      "properties": {"sec": {"type": "integer", "minimum": 0},
                                     "nsec": {"type": "integer", "minimum": 0,
                                              "maximum": 999999999}}},
        "level": {"type": "integer", "minimum": 0, "maximum": 5},
        "message": {"type": "string"},
        "name": {"type": "string"},
        "file": {"type": "string"},
        "line": {"type": "integer", "minimum": 0},
    },
}
#: event kind -> foxglove.Log level
LOG_LEVELS = {"info": 2, "terminated": 2, "warning": 3, "discard": 3, "fallen": 3,
              "error": 4, "fatal": 5}


def _forget_log():
    from .. import crash
    crash.set_log(None)


class _GuardedStream:
    """The output file as the MCAP writer sees it: an ``OSError`` while writing (ENOSPC,
    EIO) becomes a :class:`ToolError` naming the log, with the partial file removed."""

    def __init__(self, raw, owner: "LogWriter"):
        self.raw = raw
        self._owner = owner

    def _guard(self, fn, *args):
        try:
            return fn(*args)
        except OSError as exc:
            self._owner._fail(exc)

    def write(self, data) -> int:
        return self._guard(self.raw.write, data)

    def tell(self) -> int:
        return self._guard(self.raw.tell)

    def flush(self) -> None:
        self._guard(self.raw.flush)

    def close(self) -> None:
        self._guard(self.raw.close)


class LogWriter:
    """Write one run's log. Use as a context manager or call :meth:`close` in ``finally``.

    ``chunk_size`` [bytes]: messages added one at a time (:meth:`Channel.write`, events) are
    written as a chunk when they reach it; :meth:`write_chunk` writes one chunk per call.
    ``compression``: ``"lz4"`` (the default: half the CPU of zstd level 1 for a file about
    17 % larger, :mod:`verifier.log.mcap_file`), ``"zstd"`` (level 1) or ``"none"``.
    ``zero``: the time zero [s since 1970 UTC, integer] the messages are stamped from
    (default :func:`verifier.log.timezero.time_zero`). ``fill``: how :meth:`write_chunk`
    writes the records, ``"c"`` (:mod:`verifier.log.records_c`, compiled at first use with
    the C compiler the FMUs need) or ``"numpy"`` (:mod:`verifier.log.records`, the
    reference); the bytes are the same.
    """

    def __init__(self, path: str | Path, *, chunk_size: int = 256 * 1024,
                 compression: str = "lz4", zero: int | None = None, fill: str = "c"):
        if compression not in ("lz4", "zstd", "none"):
            raise ValueError(f"unsupported compression {compression!r}")
        if fill not in ("c", "numpy"):
            raise ValueError(f"unsupported record fill {fill!r}")
        if fill == "c":
            from .records_c import load
            load()   # built (once per machine) before the file is opened
        self._fill = fill
        zero, rule = time_zero() if zero is None else (int(zero), "given")
        self.zero_ns = zero * 1_000_000_000
        self.path = Path(path)
        self.partial = self.path.with_name(self.path.name + ".partial")
        self._failed = False
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except (FileExistsError, NotADirectoryError):
            raise ToolError(f"cannot write log {self.path}: a part of {self.path.parent} is "
                            "a file, not a folder") from None
        except OSError as exc:
            raise ToolError(f"cannot write log {self.path}: {exc.strerror}") from None
        try:
            # a stale .partial (or a link planted there) is replaced, never written through
            if os.path.lexists(self.partial):
                os.unlink(self.partial)
            fd = os.open(self.partial, os.O_WRONLY | os.O_CREAT | os.O_EXCL
                         | getattr(os, "O_NOFOLLOW", 0), 0o644)
            self._stream = _GuardedStream(os.fdopen(fd, "wb"), self)
        except OSError as exc:
            raise ToolError(f"cannot write log {self.partial}: {exc.strerror}") from None
        from .. import __version__, crash
        from .mcap_file import McapFile
        crash.set_log(self.partial, self.path)   # an FMU crash renames what ran into place
        self._file = McapFile(self._stream, "" if compression == "none" else compression)
        self._file.start(PROFILE, f"balance-verifier {__version__}")
        self._file.metadata(META_TIME, {
            "zero_ns": str(self.zero_ns), "zero_utc": iso_date(zero), "rule": rule,
            "log_time": "zero_ns + round(t * 1e9) ns, t the simulation time [s]"})
        self._chunk_size = chunk_size
        self._channels: dict[str, Channel] = {}
        self._events_id: int | None = None
        self._log_id: int | None = None
        self._pending: list[tuple[int, int, bytes]] = []   #: (channel, log_time, record)
        self._pending_bytes = 0
        self._sequence: dict[int, int] = {}
        self._steps: dict[tuple, tuple] = {}
        self._closed = False
        self._wall_start = time.time()
        self._perf_start = time.perf_counter()

    # -- records -------------------------------------------------------------------------
    def stamp(self, t: float) -> int:
        """The log time [ns] of simulation time ``t`` [s]: time zero + round(t * 1e9)."""
        return self.zero_ns + round(t * 1e9)

    def metadata(self, name: str, data: dict) -> None:
        """A metadata record; values are converted to text (JSON for non-strings)."""
        if name in (META_WALLCLOCK, META_TIME):
            raise ValueError(f"the {name} record is written by the writer itself")
        self._file.metadata(name, {str(k): v if isinstance(v, str) else json.dumps(v)
                                   for k, v in data.items()})

    def manifest(self, manifest) -> None:
        """The run manifest (a :class:`verifier.log.manifest.RunManifest`): its records."""
        for name, data in manifest.records():
            self.metadata(name, data)

    def channel(self, component: str, fields: list[Field]) -> Channel:
        """Registers ``component``'s channel (topic ``/component``, one protobuf message of
        ``fields`` per communication point) and returns it."""
        proto = proto_names([f.name for f in fields])
        schema = file_descriptor_set(PACKAGE, component, list(zip(proto, [f.type for f in
                                                                           fields])))
        sid = self._file.schema(f"{PACKAGE}.{component}", "protobuf", schema)
        cid = self._file.channel(f"/{component}", "protobuf", sid,
                                 {"component": component,
                                  "fields": channel_fields(fields, proto)})
        ch = Channel(self, cid, fields)
        self._channels[component] = ch
        return ch

    def write_chunk(self, t0: float, h: float, k0: int, rows: int, channels) -> None:
        """Messages of communication points ``k0 .. k0+rows-1`` (t_k = t0 + k h) of every
        channel, as one MCAP chunk: ``channels`` is a list of (Channel, reals, ints, bools)
        with 2-D arrays whose rows are the points (Booleans as integers, nonzero = true), or
        the master's chunk storage (flat ctypes arrays of rows: doubles, C ints, C ints).
        In the chunk the messages are ordered by point, then by channel in list order (an
        input next to the output it copies compresses to a back-reference)."""
        if rows <= 0:
            return
        key = tuple(ch.id for ch, *_ in channels)
        recs = self._steps.get(key)
        if recs is None or recs.cap < rows:
            if self._fill == "c":
                from .records_c import CChunkRecords as Records
            else:
                from .records import ChunkRecords as Records
            recs = Records([ch for ch, *_ in channels], max(rows, recs.cap if recs else 0))
            self._steps[key] = recs
        data, ns = recs.fill(k0, rows, t0, h, self.zero_ns, [cols for _, *cols in channels])
        if not self._pending and rows == recs.cap:
            # the usual case: the kept message index of a full chunk, its times replaced
            index, positions = recs.full_index(ns)
            self._file.write_chunk(data, int(ns[0]), int(ns[-1]), index, positions,
                                   dict.fromkeys(recs.ids, rows))
            return
        head = b"".join(r for _, _, r in self._pending)
        indexes = self._pending_indexes()
        times = [int(x) for x in ns]
        for cid, off in zip(recs.ids, recs.offsets):
            first = len(head) + off
            old_times, old_offs = indexes.get(cid, ([], []))
            indexes[cid] = (old_times + times,
                            old_offs + list(range(first, first + rows * recs.step, recs.step)))
        self._pending, self._pending_bytes = [], 0
        self._file.chunk(head + bytes(data) if head else data, indexes)

    def event(self, t: float, kind: str, component: str = "", message: str = "") -> None:
        """Logs an event ``kind`` of ``component`` at time ``t`` in s (also as a Foxglove log
        message at that time)."""
        from .mcap_file import message_record
        if self._events_id is None:
            sid = self._file.schema("verifier.event", "jsonschema",
                                    json.dumps(EVENT_SCHEMA, separators=(",", ":")).encode())
            self._events_id = self._file.channel(EVENTS_TOPIC, "json", sid, {})
        ns = self.stamp(t)
        data = json.dumps({"t": t, "kind": kind, "component": component, "message": message},
                          separators=(",", ":")).encode()
        seq = self._next_sequence(self._events_id)
        self._add_pending(self._events_id, ns, message_record(self._events_id, seq, ns, data),
                          raw=True)
        # the same event for Foxglove's Log panel (its timestamp: the message's log time)
        if self._log_id is None:
            sid = self._file.schema("foxglove.Log", "jsonschema",
                                    json.dumps(FOXGLOVE_LOG_SCHEMA,
                                               separators=(",", ":")).encode())
            self._log_id = self._file.channel(LOG_TOPIC, "json", sid, {})
        log = json.dumps({"timestamp": {"sec": ns // 1_000_000_000,
                                        "nsec": ns % 1_000_000_000},
                          "level": LOG_LEVELS.get(kind, 2),
                          "message": f"{kind}: {message}" if message else kind,
                          "name": component or "master", "file": "", "line": 0},
                         separators=(",", ":")).encode()
        seq = self._next_sequence(self._log_id)
        self._add_pending(self._log_id, ns, message_record(self._log_id, seq, ns, log), raw=True)

    def _next_sequence(self, cid: int) -> int:
        k = self._sequence.get(cid, 0)
        self._sequence[cid] = k + 1
        return k

    def _add_pending(self, cid: int, ns: int, record: bytes, raw: bool = False) -> None:
        self._pending.append((cid, ns, record))
        self._pending_bytes += len(record)
        if self._pending_bytes >= self._chunk_size:
            self._write_pending()

    def _pending_indexes(self) -> dict:
        by: dict[int, tuple[list, list]] = {}
        pos = 0
        for cid, ns, rec in self._pending:
            times, offs = by.setdefault(cid, ([], []))
            times.append(ns)
            offs.append(pos)
            pos += len(rec)
        return by

    def _write_pending(self) -> None:
        if self._pending:
            records = b"".join(r for _, _, r in self._pending)
            indexes = self._pending_indexes()
            self._pending, self._pending_bytes = [], 0
            self._file.chunk(records, indexes)

    def flush(self) -> None:
        """Write the messages added one at a time so far and flush the file."""
        self._write_pending()
        self._stream.flush()

    def close(self, end: dict | None = None) -> Path:
        """Write the ``end`` record, the ``wallclock`` record, the summary; rename into place."""
        if self._closed:
            return self.path
        self._closed = True
        _forget_log()
        if self._failed:
            return self.path   # the write error is being reported; nothing left to write
        try:
            self._write_pending()
            if end is not None:
                self.metadata(META_END, end)
            self._file.metadata(META_WALLCLOCK, self._wallclock())
            self._file.finish()
            self._stream.close()
            os.replace(self.partial, self.path)
        except ToolError:
            raise
        except OSError as exc:
            self._fail(exc)
        return self.path

    def _fail(self, exc: OSError):
        """A write failed (disk full, I/O error): remove the partial file, which cannot be
        completed and would only keep the space, and report the log's path."""
        self._failed = True
        _forget_log()
        try:
            self._stream.raw.close()
        except OSError:
            pass
        try:
            self.partial.unlink(missing_ok=True)
        except OSError:
            pass
        raise ToolError(f"cannot write log {self.path}: {exc.strerror or exc} (the partial "
                        f"file {self.partial.name} was removed)") from None

    def discard(self) -> None:
        """Drop the partial file (bad input found before the run started)."""
        if not self._closed:
            self._closed = True
            _forget_log()
            try:
                self._stream.raw.close()
            except OSError:
                pass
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
