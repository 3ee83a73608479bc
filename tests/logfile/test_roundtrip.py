"""Write real MAVLink frames and project topics, read them back with our reader and mcap's."""

from __future__ import annotations

import json
import math

import jsonschema
import pytest
from mcap.reader import make_reader

from tests.logfile import T0_NS, FakeClock, Link, sample_messages
from uav_energy.errors import LogFormatError
from uav_energy.logfile import LogReader, LogWriter
from uav_energy.logfile import format as fmt
from uav_energy.mavlink import dialect
from uav_energy.mavlink.dialect import mavlink
from uav_energy.mavlink.json_codec import schema_name

STEP_NS = 20_000_000  # 50 Hz


@pytest.fixture
def log(tmp_path):
    """A finished log of the sample messages, four times over: (path, [(t, frame, msg)])."""
    path = tmp_path / "flight.mcap"
    link = Link()
    clock = FakeClock(T0_NS + 5_000_000_000)
    written = []
    with LogWriter(
        path, source="test:roundtrip", metadata={"vehicle": "phantom2"}, clock=clock
    ) as w:
        for i, msg in enumerate(sample_messages() * 4):
            frame, decoded = link.frame(msg)
            t = T0_NS + i * STEP_NS
            w.write_mavlink(frame, decoded, t)
            written.append((t, frame, decoded))
            clock.advance(0.001)
    return path, written


def _same_value(logged, decoded_value, ctype):
    """A JSON value against pymavlink's decoded value; null means NaN or infinite."""
    if isinstance(decoded_value, list):
        return len(logged) == len(decoded_value) and all(
            _same_value(a, b, ctype) for a, b in zip(logged, decoded_value, strict=True)
        )
    if ctype in ("float", "double"):
        if not math.isfinite(decoded_value):
            return logged is None
        return logged == pytest.approx(decoded_value, rel=1e-12, abs=0.0)
    if ctype == "char":
        return logged == decoded_value
    return logged == decoded_value


def test_raw_frames_read_back_byte_for_byte_with_their_log_times(log):
    path, written = log
    with LogReader(path) as reader:
        frames = list(reader.frames())
    assert frames == [(t, frame) for t, frame, _ in written]


def test_json_topics_match_a_fresh_parse_of_the_raw_frames_field_by_field(log):
    path, _ = log
    with LogReader(path) as reader:
        raw = list(reader.frames())
        decoded_topics = [m for m in reader.json_messages() if m[0].startswith("/mavlink/")]
    parser = mavlink.MAVLink(None)  # independent of the writer's parser
    assert len(decoded_topics) == len(raw)
    for (t, frame), (topic, t_json, obj) in zip(raw, decoded_topics, strict=True):
        msg = parser.parse_char(frame)
        assert topic == f"/mavlink/{msg.get_type()}"
        assert t_json == t
        assert (obj["_sysid"], obj["_compid"], obj["_seq"], obj["_msgid"]) == (
            msg.get_srcSystem(),
            msg.get_srcComponent(),
            msg.get_seq(),
            msg.get_msgId(),
        )
        for name, ctype in zip(msg.fieldnames, msg.fieldtypes, strict=True):
            value = msg.format_attr(name) if ctype == "char" else getattr(msg, name)
            assert _same_value(obj[name], value, ctype), (msg.get_type(), name, obj[name], value)


def test_mcap_own_reader_sees_the_same_messages_schemas_and_times(log):
    path, written = log
    with LogReader(path) as reader:
        ours = [(r.topic, r.log_time_ns, r.data, r.schema_name) for r in reader.records()]
    with open(path, "rb") as f:
        theirs = [
            (channel.topic, message.log_time, message.data, schema.name)
            for schema, channel, message in make_reader(f, validate_crcs=True).iter_messages()
        ]
    assert theirs == ours
    assert len(ours) == 2 * len(written)


def test_every_channel_has_a_schema_and_json_channels_are_jsonschema_and_json(log):
    path, _ = log
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    raw = [c for c in summary.channels.values() if c.topic == fmt.RAW_TOPIC]
    assert len(raw) == 1
    assert raw[0].message_encoding == "mavlink2"
    assert raw[0].metadata == {"dialect": "ardupilotmega", "mavlink_version": "2"}
    raw_schema = summary.schemas[raw[0].schema_id]
    assert (raw_schema.name, raw_schema.encoding, raw_schema.data) == (
        "mavlink.frame",
        "mavlink-dialect",
        b"ardupilotmega",
    )
    for channel in summary.channels.values():
        assert channel.schema_id in summary.schemas, channel.topic
        if channel.topic == fmt.RAW_TOPIC:
            continue
        schema = summary.schemas[channel.schema_id]
        msgname = channel.topic.removeprefix("/mavlink/")
        assert channel.message_encoding == "json"
        assert schema.encoding == "jsonschema"
        assert schema.name == f"mavlink.ardupilotmega.{msgname}" == schema_name(msgname)
        jsonschema.Draft202012Validator.check_schema(json.loads(schema.data))


def test_every_json_payload_validates_against_its_channel_schema(log):
    path, _ = log
    with open(path, "rb") as f:
        reader = make_reader(f)
        validators = {}
        checked = 0
        for schema, channel, message in reader.iter_messages():
            if channel.message_encoding != "json":
                continue
            if schema.id not in validators:
                validators[schema.id] = jsonschema.Draft202012Validator(json.loads(schema.data))
            validators[schema.id].validate(json.loads(message.data))
            checked += 1
    assert checked == 4 * len(sample_messages())


def test_nan_and_infinity_are_written_as_null(log):
    path, _ = log
    with LogReader(path) as reader:
        esc = [obj for topic, _, obj in reader.json_messages("/mavlink/ESC_STATUS")]
        hud = [obj for topic, _, obj in reader.json_messages("/mavlink/VFR_HUD")]
    assert esc[1]["voltage"][1] is None and esc[1]["current"][2:] == [None, None]
    assert esc[0]["voltage"] == pytest.approx([15.9, 15.8, 15.9, 15.85], rel=1e-6)
    assert hud[0]["climb"] is None and hud[0]["alt"] == pytest.approx(30.25)


def test_log_time_is_the_given_unix_ns_and_publish_time_the_clock(log):
    path, written = log
    with LogReader(path) as reader:
        raw = list(reader.records(fmt.RAW_TOPIC))
        summary = reader.summary()
    assert [r.log_time_ns for r in raw] == [t for t, _, _ in written]
    publish = [r.publish_time_ns for r in raw]
    assert publish[0] == T0_NS + 5_000_000_000
    assert publish == sorted(publish) and publish[-1] - publish[0] == 1_000_000 * (len(raw) - 1)
    assert summary.start_log_time_ns == written[0][0]
    assert summary.end_log_time_ns == written[-1][0]


def test_metadata_names_format_version_dialect_source_and_extras(log):
    path, _ = log
    with LogReader(path) as reader:
        summary = reader.summary()
    assert dict(summary.metadata) == {
        "format": "uav-energy-log",
        "format_version": "1",
        "dialect": "ardupilotmega",
        "source": "test:roundtrip",
        "vehicle": "phantom2",
    }
    assert summary.format_version == "1"
    with open(path, "rb") as f:
        records = list(make_reader(f).iter_metadata())
    assert [m.name for m in records] == ["uav_energy"]


def test_summary_counts_topics_and_schema_names(log):
    path, written = log
    with LogReader(path) as reader:
        summary = reader.summary()
    assert summary.has_summary and summary.problem is None
    by_topic = {t.topic: t for t in summary.topics}
    assert by_topic["/mavlink/raw"].message_count == len(written)
    assert by_topic["/mavlink/BATTERY_STATUS"].message_count == 8
    assert by_topic["/mavlink/ESC_STATUS"].schema_name == "mavlink.ardupilotmega.ESC_STATUS"
    assert summary.message_count == 2 * len(written)


def test_project_topic_round_trips_with_its_schema_and_nan_as_null(tmp_path):
    path = tmp_path / "predictions.mcap"
    schema = {
        "type": "object",
        "properties": {
            "remaining_flight_time_s": {"type": ["number", "null"]},
            "pack": {"type": "integer"},
        },
        "required": ["remaining_flight_time_s", "pack"],
    }
    with LogWriter(path, source="test") as w:
        w.write_json(
            "/uav_energy/prediction",
            "uav_energy.Prediction",
            schema,
            {"remaining_flight_time_s": 612.5, "pack": 0},
            T0_NS,
        )
        w.write_json(
            "/uav_energy/prediction",
            "uav_energy.Prediction",
            schema,
            {"remaining_flight_time_s": math.nan, "pack": 1},
            T0_NS + 1,
        )
    with LogReader(path) as reader:
        got = list(reader.json_messages())
        (topic,) = reader.summary().topics
    assert got == [
        ("/uav_energy/prediction", T0_NS, {"remaining_flight_time_s": 612.5, "pack": 0}),
        ("/uav_energy/prediction", T0_NS + 1, {"remaining_flight_time_s": None, "pack": 1}),
    ]
    assert (topic.schema_name, topic.message_encoding) == ("uav_energy.Prediction", "json")
    for _, _, obj in got:
        jsonschema.validate(obj, schema)


def test_finished_file_reads_in_log_time_order_and_unfinished_in_file_order(tmp_path):
    path = tmp_path / "ooo.mcap"
    # two sources with interleaved clocks, small chunks so the order spans chunks
    times = [T0_NS + (i * 7919) % 1000 * 1_000_000 for i in range(1000)]
    snapshot = b""
    with LogWriter(path, source="test", chunk_size_bytes=512) as w:
        for i, t in enumerate(times):
            w.write_json("/truth", "uav_energy.Truth", {"type": "object"}, {"i": i}, t)
        w.flush()
        snapshot = path.read_bytes()
    unfinished = tmp_path / "unfinished.mcap"
    unfinished.write_bytes(snapshot)
    with LogReader(path) as reader:
        ordered = [r.log_time_ns for r in reader.records()]
    assert ordered == sorted(times)
    with LogReader(unfinished) as reader:
        in_file_order = []
        with pytest.raises(LogFormatError, match="without the MCAP footer"):
            for r in reader.records():
                in_file_order.append(r.log_time_ns)
    assert in_file_order == times


def test_topic_and_time_filters_select_half_open_ranges(log):
    path, written = log
    start, end = written[3][0], written[10][0]
    with LogReader(path) as reader:
        got = list(reader.records(topics=["/mavlink/raw"], start_ns=start, end_ns=end))
        hb = list(reader.records(topics="/mavlink/HEARTBEAT"))
    assert [r.log_time_ns for r in got] == [t for t, _, _ in written[3:10]]
    assert {r.topic for r in hb} == {"/mavlink/HEARTBEAT"} and len(hb) == 4


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_each_compression_reads_back_with_both_readers(tmp_path, compression):
    path = tmp_path / f"{compression}.mcap"
    link = Link()
    with LogWriter(path, source="test", compression=compression, chunk_size_bytes=256) as w:
        for i, msg in enumerate(sample_messages()):
            w.write_mavlink(*link.frame(msg), T0_NS + i)
    with LogReader(path) as reader:
        ours = [(r.topic, r.data) for r in reader.records()]
    with open(path, "rb") as f:
        theirs = [
            (c.topic, m.data) for _, c, m in make_reader(f, validate_crcs=True).iter_messages()
        ]
    assert ours == theirs and len(ours) == 2 * len(sample_messages())


def test_mavlink1_and_signed_frames_are_kept_verbatim(tmp_path):
    path = tmp_path / "mixed.mcap"
    link = Link()
    v1, v1_msg = link.frame(
        mavlink.MAVLink_heartbeat_message(2, 3, 81, 4, 4, 3), force_mavlink1=True
    )
    link.sender.signing.secret_key = bytes(range(32))
    link.sender.signing.sign_outgoing = True
    link.sender.signing.timestamp = 1
    signed, signed_msg = link.frame(mavlink.MAVLink_heartbeat_message(2, 3, 81, 4, 4, 3))
    assert v1[0] == 0xFE and signed[0] == 0xFD and len(signed) == 10 + 9 + 2 + 13
    with LogWriter(path, source="test") as w:
        w.write_mavlink(v1, v1_msg, T0_NS)
        w.write_mavlink(signed, signed_msg, T0_NS + 1)
    with LogReader(path) as reader:
        assert [f for _, f in reader.frames()] == [v1, signed]


def test_the_format_names_the_adapters_dialect():
    assert fmt.DIALECT == dialect.DIALECT


@pytest.mark.parametrize("shuffled", [False, True], ids=["chunks-in-order", "chunks-overlap"])
def test_frames_come_in_mcap_log_time_order_with_windows(tmp_path, shuffled):
    """``frames()`` concatenates chunks that follow each other in log time and merges
    chunks that overlap: either way the order (ties in file order) and the half-open window
    are those of mcap's own reader in log-time order."""
    path = tmp_path / "frames.mcap"
    link = Link()
    msgs = sample_messages() * 40
    times = [T0_NS + ((i * 7919) % 997 if shuffled else i // 3) * STEP_NS for i in range(len(msgs))]
    with LogWriter(path, source="test", chunk_size_bytes=600) as w:
        for msg, t in zip(msgs, times, strict=True):
            frame, decoded = link.frame(msg)
            w.write_mavlink(frame, decoded, t)
            w.write_json("/truth", "uav_energy.Truth", {"type": "object"}, {"t": t}, t)
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
        assert summary is not None and len(summary.chunk_indexes) > 10
        f.seek(0)
        expected = [
            (m.log_time, bytes(m.data))
            for _, _, m in make_reader(f).iter_messages(topics=[fmt.RAW_TOPIC], log_time_order=True)
        ]
    start, end = sorted(times)[len(times) // 4], sorted(times)[3 * len(times) // 4]
    with LogReader(path) as reader:
        assert list(reader.frames()) == expected
        window = list(reader.frames(start_ns=start, end_ns=end))
    assert window == [(t, d) for t, d in expected if start <= t < end]
