"""For Foxglove: the run's events are also foxglove.Log messages on /log (valid against the
schema in the file, stamped with the event's time), and the shipped layout names only
topics and fields a closed-loop log has."""

import json
from importlib import resources
from pathlib import Path

import jsonschema
import pytest
from mcap.reader import make_reader

import verifier
from verifier.log import read_log

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def fallen_log(tmp_path_factory):
    """The 10 N / 0.5 s push on the real actuator: the vehicle falls at about 1.2 s."""
    log = tmp_path_factory.mktemp("fg") / "fall.mcap"
    verifier.simulate(ROOT / "requirements" / "sensor_ranges_actuator_limited.yaml", log=log)
    return log


def test_events_are_foxglove_log_messages(fallen_log):
    events = read_log(fallen_log).events
    assert [e.kind for e in events] == ["fallen"]
    with open(fallen_log, "rb") as f:
        got = [(schema, msg) for schema, _, msg in make_reader(f).iter_messages(topics=["/log"])]
    zero = read_log(fallen_log).time_zero_ns     # the log's date (test_log_time_zero.py)
    assert len(got) == len(events)
    for (schema, msg), event in zip(got, events):
        assert schema.name == "foxglove.Log" and schema.encoding == "jsonschema"
        body = json.loads(msg.data)
        jsonschema.validate(body, json.loads(schema.data))
        ns = zero + round(event.time * 1e9)
        assert msg.log_time == ns
        assert body["timestamp"] == {"sec": ns // 10 ** 9, "nsec": ns % 10 ** 9}
        assert body["level"] == 3 and body["name"] == "plant"       # WARNING
        assert event.message in body["message"]
    # the reader does not take /log for a component's signals
    assert not any(k.startswith("log.") for k in read_log(fallen_log).signals)


def test_the_shipped_layout_names_what_the_log_has(fallen_log):
    layout = json.loads(resources.files("verifier").joinpath("data", "foxglove_layout.json")
                        .read_text("utf-8"))
    with open(fallen_log, "rb") as f:
        summary = make_reader(f).get_summary()
    fields = {}
    for ch in summary.channels.values():
        fields[ch.topic] = {x["field"] for x in json.loads(ch.metadata["fields"])} \
            if "fields" in ch.metadata else set()
    panels = layout["configById"]
    paths = [p["value"] for cfg in panels.values() for p in cfg.get("paths", [])]
    assert len(paths) >= 8
    for path in paths:
        topic, _, field = path.rpartition(".")
        assert topic in fields and field in fields[topic], path
    for cfg in panels.values():
        for key in ("topicToRender", "topicPath"):
            if key in cfg:
                assert cfg[key] in fields, cfg[key]

    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])
    assert sorted(leaves(layout["layout"])) == sorted(panels)
