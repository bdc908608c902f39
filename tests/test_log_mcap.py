"""MCAP log writer and reader, checked with the independent ``mcap`` reader (CRCs validated)
and ``mcap-protobuf-support``'s decoder, which builds the message classes from the
FileDescriptorSet in the file."""

from __future__ import annotations

import json
import math
import struct
import tracemalloc

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from verifier.errors import InputError
from verifier.log import Field, LogWriter, read_log

FIELDS = [Field("x", "Real", "m", "position"), Field("v", "Real", "m/s"),
          Field("counts", "Integer", causality="input"), Field("flag", "Boolean")]


def _write(path, n=100, chunk_size=256 * 1024, values=None, close=True, compression="lz4"):
    w = LogWriter(path, chunk_size=chunk_size, compression=compression)
    w.metadata("run", {"scheme": "jacobi", "steps": n})
    ch = w.channel("plant", FIELDS)
    for k in range(n):
        x, v = values[k] if values is not None else (k * 0.1, -k / 3)
        ch.write(k * 1e-3, (x, v), (k - 50,), (k % 3 == 0,))
    w.event(n * 1e-3, "info", "plant", "done")
    if close:
        w.close({"status": "completed"})
    return w


def test_roundtrip_is_bit_exact(tmp_path):
    rng = np.random.default_rng(0)
    values = [(float(a), float(b)) for a, b in rng.normal(size=(200, 2)) * 10.0 ** rng.integers(
        -300, 300, size=(200, 2))]
    values[7] = (-0.0, 5e-324)
    values[8] = (1.7976931348623157e308, 1 / 3)
    _write(tmp_path / "a.mcap", 200, values=values)
    d = read_log(tmp_path / "a.mcap")
    assert d.status == "completed" and not d.truncated
    got = d["plant.x"].values
    np.testing.assert_array_equal(got, [x for x, _ in values])
    assert math.copysign(1.0, got[7]) == -1.0
    np.testing.assert_array_equal(d["plant.v"].values, [v for _, v in values])
    np.testing.assert_array_equal(d["plant.counts"].values, np.arange(200) - 50)
    assert d["plant.counts"].values.dtype == np.int64
    np.testing.assert_array_equal(d["plant.flag"].values, np.arange(200) % 3 == 0)
    np.testing.assert_array_equal(d["plant.x"].t, np.arange(200) * 1e-3)
    assert d["plant.x"].unit == "m" and d["plant.x"].description == "position"
    assert d.metadata["run"] == {"scheme": "jacobi", "steps": "200"}
    assert [(e.kind, e.message) for e in d.events] == [("info", "done")]


def test_non_finite_values_are_kept_bit_exact(tmp_path):
    odd_nan = struct.unpack("<d", struct.pack("<Q", 0x7FF8_0000_0000_0123))[0]
    _write(tmp_path / "n.mcap", 3, values=[(math.nan, 1.0), (math.inf, -math.inf),
                                           (odd_nan, 3.0)])
    d = read_log(tmp_path / "n.mcap")
    x, v = d["plant.x"].values, d["plant.v"].values
    assert math.isnan(x[0]) and x[1] == math.inf and v[1] == -math.inf
    assert struct.pack("<d", x[2]) == struct.pack("<d", odd_nan)
    with open(tmp_path / "n.mcap", "rb") as f:
        msgs = [m for _, _, _, m in make_reader(f, decoder_factories=[DecoderFactory()])
                .iter_decoded_messages(["/plant"])]
    assert math.isnan(msgs[0].x) and msgs[1].x == math.inf and msgs[1].v == -math.inf


@pytest.mark.parametrize("compression", ["lz4", "zstd", "none"])
def test_independent_reader_schema_chunks_and_times(tmp_path, compression):
    _write(tmp_path / "c.mcap", 5000, chunk_size=16 * 1024, compression=compression)
    with open(tmp_path / "c.mcap", "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        summary = reader.get_summary()
        assert header.profile == "balance-verifier"
        assert len(summary.chunk_indexes) > 5
        name = "" if compression == "none" else compression
        assert all(c.compression == name for c in summary.chunk_indexes)
        assert all((c.compressed_size < c.uncompressed_size) == bool(name)
                   for c in summary.chunk_indexes)
        schema = next(s for s in summary.schemas.values() if s.name == "verifier.plant")
        assert schema.encoding == "protobuf"
        channel = next(c for c in summary.channels.values() if c.topic == "/plant")
        assert channel.message_encoding == "protobuf"
        fields = {f["name"]: f for f in json.loads(channel.metadata["fields"])}
        assert fields["x"]["unit"] == "m" and fields["x"]["description"] == "position"
        assert fields["counts"]["causality"] == "input" and fields["t"]["unit"] == "s"
        # stamped from the time zero the 'time' record gives (tests/test_log_time_zero.py)
        zero = int(next(m for m in reader.iter_metadata() if m.name == "time")
                   .metadata["zero_ns"])
        n = 0
        for _, ch, message, decoded in reader.iter_decoded_messages(topics=["/plant"]):
            assert message.log_time == message.publish_time == zero + round(decoded.t * 1e9)
            assert decoded.x == n * 0.1 and decoded.v == -n / 3  # bit-exact doubles
            assert decoded.counts == n - 50 and decoded.flag == (n % 3 == 0)
            assert message.sequence == n
            n += 1
        assert n == 5000 == summary.statistics.channel_message_counts[ch.id]
        # the message indexes point at the messages (random access by time)
        some = list(reader.iter_messages(topics=["/plant"],
                                         starting_at=zero + round(4200 * 1e-3 * 1e9),
                                         ending_before=zero + round(4300 * 1e-3 * 1e9)))
        assert [m.sequence for _, _, m in some] == list(range(4200, 4300))
        events = [json.loads(m.data) for _, _, m in reader.iter_messages(["/events"])]
        assert events == [{"t": 5.0, "kind": "info", "component": "plant", "message": "done"}]


def test_partial_file_until_closed_and_truncation_tolerated(tmp_path):
    path = tmp_path / "p.mcap"
    w = _write(path, 3000, chunk_size=8 * 1024, close=False)
    w.flush()
    assert not path.exists() and w.partial.exists()
    d = read_log(w.partial)  # a writer killed here: readable up to the last chunk
    assert d.truncated and d.status == "incomplete" and len(d["plant.x"]) == 3000
    w.close({"status": "completed"})
    assert path.exists() and not w.partial.exists()
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    d = read_log(cut)
    assert d.truncated and 0 < len(d["plant.x"]) < 3000
    np.testing.assert_array_equal(d["plant.x"].values, np.arange(len(d["plant.x"])) * 0.1)
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap file at all")
    with pytest.raises(InputError, match="not a readable MCAP"):
        read_log(tmp_path / "junk.mcap")
    with pytest.raises(InputError, match="no such log"):
        read_log(tmp_path / "missing.mcap")


def test_discard_leaves_nothing(tmp_path):
    w = LogWriter(tmp_path / "d.mcap")
    w.discard()
    assert list(tmp_path.iterdir()) == []


def test_only_the_wallclock_record_differs_between_reruns(tmp_path):
    import time
    _write(tmp_path / "1.mcap", 500)
    time.sleep(0.01)
    _write(tmp_path / "2.mcap", 500)
    a, b = (tmp_path / "1.mcap").read_bytes(), (tmp_path / "2.mcap").read_bytes()
    assert len(a) == len(b) and a != b
    diff = [i for i in range(len(a)) if a[i] != b[i]]
    start = a.index(b"wallclock")
    end = a.index(b"elapsed_s", start) + 60
    assert start < diff[0] and diff[-1] < end
    assert read_log(tmp_path / "1.mcap").metadata["wallclock"]["started_utc"].endswith("Z")


def test_memory_does_not_grow_with_run_length(tmp_path):
    def peak(n):
        tracemalloc.start()
        w = LogWriter(tmp_path / f"m{n}.mcap", chunk_size=64 * 1024)
        ch = w.channel("plant", FIELDS)
        for k in range(n):
            ch.write(k * 1e-3, (k * 0.5, 1.0), (k,), (0,))
        w.close({"status": "completed"})
        _, top = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        return top
    small, large = peak(2000), peak(20000)
    assert large < 2 * small
