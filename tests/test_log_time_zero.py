"""Log times are offset to a date (Foxglove showed 1970): every message is stamped
time zero + t, the ``time`` metadata record gives the zero, and the simulation time stays
exact. Checked with the independent ``mcap`` reader and ``mcap-protobuf-support``'s decoder;
logs stamped from 0 (written before the record) still read the same."""

import csv
import json
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from verifier.cli import main
from verifier.log import read_log
from verifier.master import simulate
from verifier.requirements.digest import log_content_sha256

DATA = Path(__file__).resolve().parent / "data"
SCENARIO = DATA / "old_log_scenario.yaml"
#: written by the version before the time record, from SCENARIO: messages stamped from 0
STAMPED_FROM_ZERO = DATA / "log_stamped_from_zero.mcap"


def _stamps(path):
    """(time record or None, [(topic, log_time, publish_time, t)] of the components'
    messages, statistics) by the mcap reader alone."""
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        summary = reader.get_summary()
        topics = [c.topic for c in summary.channels.values() if c.message_encoding == "protobuf"]
        rows = [(channel.topic, message.log_time, message.publish_time, decoded.t)
                for _, channel, message, decoded in reader.iter_decoded_messages(topics)]
        stats = summary.statistics
    return meta.get("time"), rows, stats


def _epoch_ns(*date) -> int:
    return int(datetime(*date, tzinfo=timezone.utc).timestamp()) * 10 ** 9


def test_a_log_is_stamped_from_2000_by_default(tmp_path, monkeypatch):
    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    log = tmp_path / "run.mcap"
    simulate(SCENARIO, log=log, record=False)
    record, rows, stats = _stamps(log)
    zero = _epoch_ns(2000, 1, 1)
    assert record["zero_ns"] == str(zero) and record["zero_utc"] == "2000-01-01T00:00:00Z"
    assert record["rule"] == "default"
    plant = [r for r in rows if r[0] == "/plant"]
    assert len(plant) == 201
    for _, log_time, publish_time, t in plant:
        assert log_time == publish_time == zero + round(t * 1e9)
    # what a viewer shows: the run from 2000-01-01 00:00:00 to 0.2 s later
    assert stats.message_start_time == zero and stats.message_end_time == zero + 200_000_000
    data = read_log(log)
    assert data.time_zero_ns == zero
    # the simulation time is exact, and is the messages' own t
    np.testing.assert_array_equal(data["plant.theta"].t, [t for *_, t in plant])
    np.testing.assert_array_equal(data["plant.theta"].t, np.arange(201) * 1e-3)


def test_source_date_epoch_dates_the_log_and_reruns_stay_byte_identical(tmp_path, monkeypatch):
    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    simulate(SCENARIO, log=tmp_path / "default.mcap", record=False)
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1767225600")          # 2026-01-01T00:00:00Z
    for name in ("a", "b"):
        simulate(SCENARIO, log=tmp_path / f"{name}.mcap", record=False)
    record, rows, stats = _stamps(tmp_path / "a.mcap")
    zero = _epoch_ns(2026, 1, 1)
    assert record["zero_ns"] == str(zero) and record["rule"] == "SOURCE_DATE_EPOCH"
    assert all(lt == pt == zero + round(t * 1e9) for topic, lt, pt, t in rows
               if topic == "/plant")
    assert stats.message_start_time == zero
    # reruns: the same bytes outside the wall-clock record
    assert log_content_sha256(tmp_path / "a.mcap") == log_content_sha256(tmp_path / "b.mcap")
    # another time zero moves the stamps only: the same signals, bit for bit
    a, d = read_log(tmp_path / "a.mcap"), read_log(tmp_path / "default.mcap")
    assert set(a.signals) == set(d.signals)
    for name, sig in d.signals.items():
        assert a[name].t.tobytes() == sig.t.tobytes()
        assert a[name].values.tobytes() == sig.values.tobytes(), name


def test_events_and_foxglove_log_messages_carry_the_dated_stamp(tmp_path, monkeypatch):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1767225600")
    log = tmp_path / "fall.mcap"
    # a push the vehicle does not survive: a 'fallen' event
    scenario = tmp_path / "fall.yaml"
    scenario.write_text("scenario:\n  duration: 3 s\n  push: {time: 0.1 s, force: 40 N, "
                        "duration: 0.3 s}\n")
    simulate(scenario, log=log, record=False)
    _, rows, _ = _stamps(log)
    zero = _epoch_ns(2026, 1, 1)
    with open(log, "rb") as f:
        reader = make_reader(f)
        events = [json.loads(m.data) for _, _, m in reader.iter_messages(["/events"])]
    with open(log, "rb") as f:
        logs = [(m.log_time, json.loads(m.data))
                for _, _, m in make_reader(f).iter_messages(["/log"])]
    assert [e["kind"] for e in events] == ["fallen"]
    assert len(logs) == 1
    ns = zero + round(events[0]["t"] * 1e9)
    log_time, body = logs[0]
    assert log_time == ns
    assert body["timestamp"] == {"sec": ns // 10 ** 9, "nsec": ns % 10 ** 9}
    assert read_log(log).events[0].time == events[0]["t"]      # simulation time


def test_a_log_stamped_from_zero_reads_exports_and_plots_as_before(tmp_path, monkeypatch):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1767225600")
    record, rows, _ = _stamps(STAMPED_FROM_ZERO)
    assert record is None
    assert all(lt == pt == round(t * 1e9) for topic, lt, pt, t in rows if topic == "/plant")
    old = read_log(STAMPED_FROM_ZERO)
    assert old.time_zero_ns == 0
    # the project's reader gives what the mcap reader decodes (truth independent of the
    # model, which may have changed since the file was written)
    with open(STAMPED_FROM_ZERO, "rb") as f:
        plant = [d for _, _, _, d in make_reader(f, decoder_factories=[DecoderFactory()])
                 .iter_decoded_messages(["/plant"])]
    np.testing.assert_array_equal(old["plant.theta"].t, [d.t for d in plant])
    np.testing.assert_array_equal(old["plant.theta"].values, [d.theta for d in plant])
    new_log = tmp_path / "new.mcap"
    simulate(SCENARIO, log=new_log, record=False)
    new = read_log(new_log)
    assert new.time_zero_ns == _epoch_ns(2026, 1, 1)
    assert set(new.signals) == set(old.signals)
    np.testing.assert_array_equal(new["plant.theta"].t, old["plant.theta"].t)
    # verify export and verify plot take both; the exported times are the simulation times
    for name, path, log in (("old", STAMPED_FROM_ZERO, old), ("new", new_log, new)):
        csv_path = tmp_path / f"{name}.csv"
        assert main(["export", str(path), "--csv", str(csv_path),
                     "--signals", "plant.theta,plant.x_t"]) == 0
        with open(csv_path, newline="") as f:
            rows = list(csv.reader(f))
        data = np.array(rows[1:], dtype=float)
        np.testing.assert_array_equal(data[:, 0], np.arange(201) * 1e-3)
        np.testing.assert_array_equal(data[:, 1], log["plant.theta"].values)
        assert main(["plot", str(path), "plant.theta", "-o", str(tmp_path / f"{name}.png")]) == 0
        assert (tmp_path / f"{name}.png").stat().st_size > 0


def test_an_unusable_source_date_epoch_is_refused_before_the_log_is_opened(tmp_path,
                                                                          monkeypatch, capsys):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "5000000000")   # year 2128
    log = tmp_path / "run.mcap"
    assert main(["simulate", str(SCENARIO), "--log", str(log)]) == 2
    err = capsys.readouterr().err.strip()
    assert "SOURCE_DATE_EPOCH" in err and "5000000000" in err and len(err.splitlines()) == 1
    assert not log.exists() and not Path(str(log) + ".partial").exists()
