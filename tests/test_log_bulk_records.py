"""The chunk-at-once path of the log writer (``LogWriter.write_chunk``: records written by the
compiled fill, or through strided NumPy views of a kept buffer, the message index of a full
chunk kept) against the message-at-a-time path (``Channel.write``: one NumPy structured record
per message), the two fills against each other byte for byte, and the MessageIndex records
against the chunks they index, parsed by the ``mcap`` package."""

from __future__ import annotations

import ctypes
import struct

import lz4.frame
import numpy as np
import pytest
import zstandard
from mcap.reader import make_reader
from mcap.records import Chunk, MessageIndex
from mcap.stream_reader import StreamReader
from mcap_protobuf.decoder import DecoderFactory

from verifier.log import Field, LogWriter, read_log

# 20 Reals: fields 2..21, so tags of one byte up to field 15 and two bytes after
WIDE = ([Field(f"r{i}", "Real", "m") for i in range(20)]
        + [Field(f"i{i}", "Integer") for i in range(3)]
        + [Field(f"b{i}", "Boolean") for i in range(2)])
NARROW = [Field("y", "Real", "m/s")]
FLAGS = [Field("on", "Boolean"), Field("n", "Integer")]   # reordered below: Integer first
FLAGS = [FLAGS[1], FLAGS[0]]
H = 1e-3


def _data(rng, n):
    """Columns per channel: (reals, ints, bools) arrays of ``n`` rows, odd values included."""
    wide = (rng.normal(size=(n, 20)) * 10.0 ** rng.integers(-300, 300, size=(n, 20)),
            rng.integers(-2 ** 31, 2 ** 31, size=(n, 3), dtype=np.int64).astype(np.int32),
            rng.integers(-3, 4, size=(n, 2)).astype(np.int32))   # nonzero = true
    wide[0][3, 0] = -0.0
    wide[0][4, 1] = struct.unpack("<d", struct.pack("<Q", 0x7FF8_0000_0000_0123))[0]
    wide[0][5, 19] = np.inf
    narrow = (rng.normal(size=(n, 1)), np.zeros((n, 0), np.int32), np.zeros((n, 0), np.int32))
    flags = (np.zeros((n, 0)), rng.integers(-5, 5, size=(n, 1)).astype(np.int32),
             rng.integers(0, 2, size=(n, 1)).astype(np.int32))
    return [wide, narrow, flags]


FILLS = ["c", "numpy"]


def _chunked(path, data, pieces, event_at=None, compression="lz4", fill="c"):
    w = LogWriter(path, compression=compression, fill=fill)
    chans = [w.channel(name, f) for name, f in (("wide", WIDE), ("narrow", NARROW),
                                                 ("flags", FLAGS))]
    k0 = 0
    for rows in pieces:
        if event_at is not None and k0 <= event_at < k0 + rows:
            w.event(event_at * H, "warning", "wide", "in the middle of a chunk")
        w.write_chunk(0.0, H, k0, rows, [(ch, *(c[k0:] for c in cols))
                                        for ch, cols in zip(chans, data)])
        k0 += rows
    w.close({"status": "completed"})


def _one_by_one(path, data, n):
    w = LogWriter(path)
    chans = [w.channel(name, f) for name, f in (("wide", WIDE), ("narrow", NARROW),
                                                 ("flags", FLAGS))]
    for k in range(n):
        for ch, (r, i, b) in zip(chans, data):
            ch.write(0.0 + k * H, r[k], i[k], b[k] != 0)
    w.close({"status": "completed"})


def _messages(path):
    with open(path, "rb") as f:
        return [(c.topic, m.sequence, m.log_time, m.publish_time, m.data)
                for _, c, m in make_reader(f, validate_crcs=True).iter_messages(
                    topics=["/wide", "/narrow", "/flags"], log_time_order=False)]


def _decompress(chunk: Chunk) -> bytes:
    if chunk.compression == "lz4":
        return lz4.frame.decompress(chunk.data)
    if chunk.compression == "zstd":
        return zstandard.ZstdDecompressor().decompress(chunk.data,
                                                       max_output_size=chunk.uncompressed_size)
    return chunk.data


def _check_message_indexes(path) -> int:
    """Every MessageIndex entry after a chunk points at a Message record of its channel with
    its log time, every message of the chunk is indexed once, and the summary's chunk index
    points at these MessageIndex records; returns the number of messages."""
    with open(path, "rb") as f:
        records = list(StreamReader(f, emit_chunks=True).records)
        f.seek(0)
        summary = make_reader(f).get_summary()
    chunks = [r for r in records if isinstance(r, Chunk)]
    assert len(chunks) == len(summary.chunk_indexes)
    total, at = 0, 0
    for chunk, ci in zip(chunks, summary.chunk_indexes):
        raw = _decompress(chunk)
        messages = {}
        p = 0
        while p < len(raw):
            op, ln = struct.unpack_from("<BQ", raw, p)
            if op == 0x05:
                cid, _, log_time = struct.unpack_from("<HIQ", raw, p + 9)
                messages[p] = (cid, log_time)
            p += 9 + ln
        at = records.index(chunk, at) + 1
        indexed = {}
        while at < len(records) and isinstance(records[at], MessageIndex):
            mi = records[at]
            for log_time, offset in mi.records:
                assert messages[offset] == (mi.channel_id, log_time)
                indexed[offset] = True
            at += 1
        assert sorted(indexed) == sorted(messages)
        assert sorted(ci.message_index_offsets) == sorted({c for c, _ in messages.values()})
        total += len(messages)
    return total


@pytest.mark.parametrize("fill", FILLS)
@pytest.mark.parametrize("compression", ["lz4", "zstd", "none"])
def test_chunks_equal_messages_written_one_by_one(tmp_path, compression, fill):
    rng = np.random.default_rng(5)
    n = 1024 * 2 + 300
    data = _data(rng, n)
    # full chunks of 1024 (the kept index), a short last one (an index built for it)
    _chunked(tmp_path / "bulk.mcap", data, [1024, 1024, 300], compression=compression,
             fill=fill)
    _one_by_one(tmp_path / "single.mcap", data, n)
    bulk, single = _messages(tmp_path / "bulk.mcap"), _messages(tmp_path / "single.mcap")
    assert len(bulk) == 3 * n
    assert sorted(bulk) == sorted(single)
    assert _check_message_indexes(tmp_path / "bulk.mcap") == 3 * n
    # and decoded by the schema in the file, without project code
    with open(tmp_path / "bulk.mcap", "rb") as f:
        got = [(m.sequence, d) for _, _, m, d in make_reader(
            f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(["/wide"])]
    reals, ints, bools = data[0]
    for k, d in got:
        assert struct.pack("<20d", *[getattr(d, f"r{i}") for i in range(20)]) == \
            reals[k].tobytes()                       # bit-exact, NaN payload and -0 included
        assert [d.i0, d.i1, d.i2] == ints[k].tolist()
        assert [d.b0, d.b1] == (bools[k] != 0).tolist()


@pytest.mark.parametrize("fill", FILLS)
def test_an_event_inside_a_chunk_is_indexed_with_it(tmp_path, fill):
    rng = np.random.default_rng(6)
    data = _data(rng, 3000)
    _chunked(tmp_path / "e.mcap", data, [1024, 1024, 952], event_at=1500, fill=fill)
    assert _check_message_indexes(tmp_path / "e.mcap") == 3 * 3000 + 2   # /events and /log
    d = read_log(tmp_path / "e.mcap")
    assert [(e.kind, e.time) for e in d.events] == [("warning", 1500 * H)]
    np.testing.assert_array_equal(d["wide.r7"].values, data[0][0][:, 7])
    np.testing.assert_array_equal(d["flags.on"].values, data[2][2][:, 0] != 0)
    np.testing.assert_array_equal(d["flags.n"].values, data[2][1][:, 0])
    np.testing.assert_array_equal(d["narrow.y"].t, np.arange(3000) * H)


@pytest.mark.parametrize("fill", FILLS)
def test_rows_past_the_first_chunk_size_grow_the_buffer(tmp_path, fill):
    # the master's last chunk holds one point more than the others (the final point)
    rng = np.random.default_rng(7)
    data = _data(rng, 1024 + 1025)
    _chunked(tmp_path / "g.mcap", data, [1024, 1025], fill=fill)
    assert _check_message_indexes(tmp_path / "g.mcap") == 3 * 2049
    d = read_log(tmp_path / "g.mcap")
    np.testing.assert_array_equal(d["wide.r19"].values, data[0][0][:, 19])
    assert list(d["wide.r0"].t[-2:]) == [2047 * H, 2048 * H]


def _chunk_records(path) -> list[bytes]:
    # every Chunk and MessageIndex record of the file, uncompressed: all of it but the
    # metadata (whose wallclock record differs from run to run)
    with open(path, "rb") as f:
        out = []
        for r in StreamReader(f, emit_chunks=True).records:
            if isinstance(r, Chunk):
                out.append(_decompress(r))
            elif isinstance(r, MessageIndex):
                out.append(repr((r.channel_id, r.records)).encode())
    return out


def _as_storage(cols):
    # one channel's columns as the master hands them over: flat ctypes arrays of rows
    # (doubles, C ints, C ints)
    return [(ct * a.size).from_buffer_copy(np.ascontiguousarray(a, dt).tobytes())
            for a, ct, dt in zip(cols, (ctypes.c_double, ctypes.c_int, ctypes.c_int),
                                 (np.float64, np.int32, np.int32))]


def test_the_compiled_fill_writes_the_reference_fills_bytes(tmp_path):
    """The compiled record fill (``records.c``) and the NumPy reference give the same chunks,
    message indexes included, for odd values (NaN payloads, -0, huge and tiny doubles, the
    int32 range, Booleans other than 0 and 1), an event inside a chunk, a chunk that grows
    the buffer, and a time step whose t0 + k h rounds (h = 0.1)."""
    rng = np.random.default_rng(8)
    data = _data(rng, 3100)
    for name, pieces, event in (("a", [1024, 1024, 1052], 2000), ("b", [7, 1024, 1025], None)):
        for fill in FILLS:
            w = LogWriter(tmp_path / f"{name}-{fill}.mcap", fill=fill)
            chans = [w.channel(n, f) for n, f in (("wide", WIDE), ("narrow", NARROW),
                                                   ("flags", FLAGS))]
            k0 = 0
            for rows in pieces:
                if event is not None and k0 <= event < k0 + rows:
                    w.event(event * 0.1, "warning", "wide", "inside")
                w.write_chunk(0.25, 0.1, k0, rows, [(ch, *(c[k0:] for c in cols))
                                                    for ch, cols in zip(chans, data)])
                k0 += rows
            w.close({"status": "completed"})
        c, ref = (_chunk_records(tmp_path / f"{name}-{f}.mcap") for f in FILLS)
        assert len(c) == len(ref) > 3 and c == ref


def test_the_masters_storage_gives_the_same_log_as_arrays(tmp_path):
    """The master hands over its ctypes chunk storage, not arrays: both fills read it as they
    read NumPy arrays of the same rows."""
    rng = np.random.default_rng(9)
    data = _data(rng, 1500)
    for fill in FILLS:
        for form in ("arrays", "storage"):
            w = LogWriter(tmp_path / f"{fill}-{form}.mcap", fill=fill)
            chans = [w.channel(n, f) for n, f in (("wide", WIDE), ("narrow", NARROW),
                                                   ("flags", FLAGS))]
            for k0, rows in ((0, 1024), (1024, 476)):
                part = [[c[k0:k0 + rows] for c in cols] for cols in data]
                if form == "storage":
                    part = [_as_storage(cols) for cols in part]
                w.write_chunk(0.0, H, k0, rows, [(ch, *cols) for ch, cols in zip(chans, part)])
            w.close({"status": "completed"})
    logs = {p.stem: _chunk_records(p) for p in tmp_path.glob("*.mcap")}
    assert len(logs) == 4 and all(v == logs["numpy-arrays"] for v in logs.values())


@pytest.mark.parametrize("fill", FILLS)
def test_storage_too_short_for_the_rows_is_refused(tmp_path, fill):
    """Fewer rows in the storage than the chunk asks for is an error, never a read past its
    end."""
    w = LogWriter(tmp_path / "s.mcap", fill=fill)
    ch = w.channel("narrow", NARROW)
    short = (ctypes.c_double * 10)()
    none = (ctypes.c_int * 0)()
    with pytest.raises(ValueError):
        w.write_chunk(0.0, H, 0, 11, [(ch, short, none, none)])
    w.close()


def test_both_fills_read_other_dtypes_alike(tmp_path):
    """Arrays of other types than the master's: Booleans are true when nonzero in the values
    given (2**32 and 0.5 too), Integers wrap to 32 bits, Reals convert - in both fills."""
    bools = np.array([[1], [2 ** 32], [0], [3], [0], [2 ** 33 + 1]], dtype=np.int64)
    halves = np.array([[0.5], [0.0], [-0.25], [0.0], [1e-300], [2.0]])
    ints = np.array([[2 ** 31], [-1], [7], [2 ** 40 + 5], [0], [-2 ** 31 - 1]], dtype=np.int64)
    fields = [Field("x", "Real"), Field("n", "Integer"), Field("b", "Boolean"),
              Field("c", "Boolean")]
    got = {}
    for fill in FILLS:
        w = LogWriter(tmp_path / f"{fill}.mcap", fill=fill)
        ch = w.channel("odd", fields)
        w.write_chunk(0.0, H, 0, 6, [(ch, ints, ints, np.hstack([bools, halves]))])
        w.close({"status": "completed"})
        got[fill] = _chunk_records(tmp_path / f"{fill}.mcap")
        d = read_log(tmp_path / f"{fill}.mcap")
        assert d["odd.b"].values.tolist() == [True, True, False, True, False, True]
        assert d["odd.c"].values.tolist() == [True, False, True, False, True, True]
        assert d["odd.n"].values.tolist() == [-2 ** 31, -1, 7, 5, 0, 2 ** 31 - 1]
        assert d["odd.x"].values.tolist() == [float(v) for v in ints[:, 0]]
    assert got["c"] == got["numpy"]
