"""LogWriter's contract: what it refuses, its lifecycle, and what it leaves on disk."""

from __future__ import annotations

import io

import pytest
from mcap.reader import make_reader

from tests.logfile import T0_NS, Link, sample_messages
from uav_energy.errors import InputError, UavEnergyError
from uav_energy.logfile import LogReader, LogWriter
from uav_energy.mavlink.dialect import mavlink

HEARTBEAT = mavlink.MAVLink_heartbeat_message(2, 3, 81, 4, 4, 3)


@pytest.fixture
def frame():
    return Link().frame(HEARTBEAT)


@pytest.mark.parametrize(
    "log_time",
    [-1, 1.5e18, float(T0_NS), True, "1767225600000000000", None, 2**64],
    ids=["negative", "float", "integral float", "bool", "str", "None", "over 64 bits"],
)
def test_rejects_timestamps_that_are_not_non_negative_64_bit_ints(tmp_path, frame, log_time):
    with LogWriter(tmp_path / "t.mcap", source="test") as w:
        with pytest.raises(InputError, match="log_time_ns"):
            w.write_mavlink(*frame, log_time)
        with pytest.raises(InputError, match="log_time_ns"):
            w.write_json("/truth", "uav_energy.Truth", {"type": "object"}, {}, log_time)
        if log_time is not None:  # publish_time_ns=None means "now, from the clock"
            with pytest.raises(InputError, match="publish_time_ns"):
                w.write_mavlink(*frame, T0_NS, publish_time_ns=log_time)
        assert dict(w.counts) == {}


def test_zero_is_a_valid_timestamp(tmp_path, frame):
    with LogWriter(tmp_path / "t.mcap", source="test") as w:
        w.write_mavlink(*frame, 0, publish_time_ns=0)
    with LogReader(tmp_path / "t.mcap") as r:
        (record,) = r.records("/mavlink/raw")
    assert (record.log_time_ns, record.publish_time_ns) == (0, 0)


def test_finish_twice_is_harmless_and_writing_after_finish_raises(tmp_path, frame):
    w = LogWriter(tmp_path / "t.mcap", source="test")
    w.write_mavlink(*frame, T0_NS)
    w.finish()
    w.finish()
    assert w.finished
    with pytest.raises(UavEnergyError, match="already finished"):
        w.write_mavlink(*frame, T0_NS)
    with pytest.raises(UavEnergyError, match="already finished"):
        w.write_json("/truth", "uav_energy.Truth", {"type": "object"}, {}, T0_NS)
    with pytest.raises(UavEnergyError, match="already finished"):
        w.flush()
    with LogReader(tmp_path / "t.mcap") as r:
        assert r.summary().has_summary and r.summary().message_count == 2


@pytest.mark.parametrize("exc", [RuntimeError("boom"), KeyboardInterrupt(), SystemExit(143)])
def test_the_context_manager_finishes_the_file_on_every_exit_path(tmp_path, frame, exc):
    path = tmp_path / "t.mcap"
    with pytest.raises(type(exc)), LogWriter(path, source="test") as w:
        w.write_mavlink(*frame, T0_NS)
        raise exc
    assert w.finished
    with LogReader(path) as r:
        summary = r.summary()
    assert summary.has_summary and summary.message_count == 2


def test_counts_are_per_topic_and_read_only(tmp_path):
    link = Link()
    with LogWriter(tmp_path / "t.mcap", source="test") as w:
        for msg in sample_messages():
            w.write_mavlink(*link.frame(msg), T0_NS)
        w.write_mavlink(*link.frame(HEARTBEAT), T0_NS, decoded=False)
        counts = w.counts
    assert counts["/mavlink/raw"] == len(sample_messages()) + 1
    assert counts["/mavlink/HEARTBEAT"] == 1 and counts["/mavlink/ESC_STATUS"] == 2
    with pytest.raises(TypeError):
        counts["/mavlink/raw"] = 0  # type: ignore[index]


def test_a_message_the_dialect_does_not_define_is_logged_as_a_raw_frame_only(tmp_path):
    payload = bytes([1, 2, 3])
    body = bytes([len(payload), 0, 0, 9, 1, 1]) + (60000).to_bytes(3, "little") + payload
    frame = b"\xfd" + body + b"\x00\x00"  # CRC unknowable without the message's CRC extra
    msg = mavlink.MAVLink(None).decode(bytearray(frame))
    assert isinstance(msg, mavlink.MAVLink_unknown)
    with LogWriter(tmp_path / "t.mcap", source="test") as w:
        w.write_mavlink(frame, msg, T0_NS)
    assert dict(w.counts) == {"/mavlink/raw": 1}


def test_rejects_bytes_that_are_not_a_mavlink_frame(tmp_path):
    with LogWriter(tmp_path / "t.mcap", source="test") as w:
        with pytest.raises(InputError, match="not a MAVLink frame"):
            w.write_mavlink(b"\x00" * 20, None, T0_NS)
        with pytest.raises(InputError, match="not a MAVLink frame"):
            w.write_mavlink(b"", None, T0_NS)


def test_project_topics_keep_one_schema_and_stay_out_of_the_mavlink_namespace(tmp_path):
    with LogWriter(tmp_path / "t.mcap", source="test") as w:
        w.write_json("/truth", "uav_energy.Truth", {"type": "object"}, {"soc": 0.5}, T0_NS)
        with pytest.raises(InputError, match=r"has schema 'uav_energy\.Truth'"):
            w.write_json("/truth", "uav_energy.Other", {"type": "object"}, {}, T0_NS)
        with pytest.raises(InputError, match="write_mavlink only"):
            w.write_json("/mavlink/HEARTBEAT", "x", {"type": "object"}, {}, T0_NS)
        with pytest.raises(InputError, match="not representable as JSON"):
            w.write_json("/alerts", "uav_energy.Alert", {"type": "object"}, {"at": object()}, T0_NS)
        with pytest.raises(InputError, match="non-empty string"):
            w.write_json("", "x", {"type": "object"}, {}, T0_NS)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"source": ""}, "source"),
        ({"source": "t", "metadata": {"format": "mine"}}, "reserved"),
        ({"source": "t", "metadata": {"pack": 3}}, "strings"),
        ({"source": "t", "flush_interval_s": 0}, "flush_interval_s"),
        ({"source": "t", "flush_interval_s": float("nan")}, "flush_interval_s"),
        ({"source": "t", "compression": "gzip"}, "compression"),
        ({"source": "t", "chunk_size_bytes": 0}, "chunk_size_bytes"),
    ],
)
def test_rejects_bad_settings_before_creating_the_file(tmp_path, kwargs, match):
    path = tmp_path / "t.mcap"
    with pytest.raises(InputError, match=match):
        LogWriter(path, **kwargs)
    assert not path.exists()


def test_a_binary_stream_is_written_and_left_open(frame):
    stream = io.BytesIO()
    with LogWriter(stream, source="test") as w:
        w.write_mavlink(*frame, T0_NS)
    assert not stream.closed
    stream.seek(0)
    messages = list(make_reader(stream).iter_messages())
    assert [c.topic for _, c, _ in messages] == ["/mavlink/raw", "/mavlink/HEARTBEAT"]


def test_the_file_is_a_valid_mcap_from_the_moment_it_is_opened(tmp_path):
    path = tmp_path / "t.mcap"
    w = LogWriter(path, source="test")
    try:
        head = path.read_bytes()
        assert head.startswith(b"\x89MCAP0\r\n") and b"uav-energy-log" in head
    finally:
        w.finish()


def test_a_json_topic_handle_writes_like_write_json_and_only_on_its_own_log(tmp_path):
    schema = {"type": "object"}
    with (
        LogWriter(tmp_path / "a.mcap", source="test") as a,
        LogWriter(tmp_path / "b.mcap", source="test") as b,
    ):
        topic = a.json_topic("/x", "X", schema)
        a.write_json_to(topic, {"v": 1.0}, T0_NS, publish_time_ns=T0_NS)
        a.write_json("/x", "X", schema, {"v": 2.0}, T0_NS + 1, publish_time_ns=T0_NS + 1)
        b.json_topic("/other", "O", schema)
        with pytest.raises(InputError, match="not a JSON topic of this log"):
            b.write_json_to(topic, {"v": 3.0}, T0_NS)  # a's handle on b
        with pytest.raises(InputError, match="write_mavlink only"):
            a.json_topic("/mavlink/x", "X", schema)
        assert a.counts["/x"] == 2
    with LogReader(tmp_path / "a.mcap") as r:
        assert [p["v"] for _, _, p in r.json_messages("/x")] == [1.0, 2.0]
    with pytest.raises(UavEnergyError, match="already finished"):
        a.json_topic("/y", "Y", schema)


def test_a_dataclass_payload_is_written_as_the_object_of_its_fields(tmp_path):
    """A record (the exporter's motors and wells) is written like the dict of its fields:
    tuples as arrays, non-finite numbers as null, nested records as objects, fields named
    "_..." left out, also where orjson declines it (an int beyond 64 bits goes through the
    standard encoder). A dataclass itself, not an instance, is refused like any other
    non-object."""
    from dataclasses import dataclass

    @dataclass(frozen=True)
    class Inner:
        x: float

    @dataclass(frozen=True)
    class Rec:
        n: int
        xs: tuple[float, ...]
        inner: Inner
        _private: float = 1.0  # left out, by orjson and by the standard encoder alike

    schema = {"type": "object"}
    rec = Rec(1, (1.5, float("nan"), float("inf")), Inner(2.0))
    with LogWriter(tmp_path / "t.mcap", source="test") as w:
        topic = w.json_topic("/rec", "Rec", schema)
        w.write_json_to(topic, rec, T0_NS)
        w.write_json(
            "/rec", "Rec", schema, {"n": 1, "xs": [1.5, None, None], "inner": {"x": 2.0}}, T0_NS + 1
        )
        w.write_json_to(topic, Rec(2**70, (), Inner(0.5)), T0_NS + 2)
        with pytest.raises(InputError, match="must be JSON objects"):
            w.write_json_to(topic, Rec, T0_NS)
        with pytest.raises(InputError, match="must be JSON objects"):
            w.write_json("/rec", "Rec", schema, (1, 2), T0_NS)
    with LogReader(tmp_path / "t.mcap") as r:
        got = [p for _, _, p in r.json_messages("/rec")]
    assert got[0] == got[1] == {"n": 1, "xs": [1.5, None, None], "inner": {"x": 2.0}}
    assert got[2] == {"n": 2**70, "xs": [], "inner": {"x": 0.5}}
