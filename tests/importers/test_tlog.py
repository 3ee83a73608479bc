"""MAVLink telemetry logs: frames copied byte for byte at their own timestamps; damage reported."""

from __future__ import annotations

import struct
from collections import Counter
from pathlib import Path

import pytest

from tests.importers import read_back
from uav_energy.errors import InputError
from uav_energy.importers import import_log
from uav_energy.mavlink.dialect import MAVLink_esc_status_message, mavlink

T0_US = 1_700_000_000_000_000  # 2023-11-14T22:13:20Z


def _frames() -> list[bytes]:
    """Real frames from two senders: MAVLink 2, one MAVLink 1, and a PX4-only message:
    record k is a GCS HEARTBEAT when k % 10 == 9, else SYS_STATUS, ESC_STATUS, ATTITUDE
    by k % 3."""
    autopilot = mavlink.MAVLink(None, srcSystem=7, srcComponent=1)
    gcs = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    out = []
    for k in range(40):
        mav = gcs if k % 10 == 9 else autopilot
        if k % 10 == 9:
            msg = mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3)
        elif k % 3 == 0:
            msg = mavlink.MAVLink_sys_status_message(
                0, 0, 0, 0, 15_800 - k, 1234, 80, 0, 0, 0, 0, 0, 0
            )
        elif k % 3 == 1:
            msg = MAVLink_esc_status_message(
                0, T0_US + k, [5000 + k, 5001, 5002, 5003], [15.5] * 4, [12.25] * 4
            )
        else:
            msg = mavlink.MAVLink_attitude_message(k * 100, 0.1, -0.2, 1.5, 0.0, 0.0, 0.0)
        out.append(bytes(msg.pack(mav, force_mavlink1=(k == 5))))
        mav.seq = (mav.seq + 1) % 256
    return out


def _record(t_us: int, frame: bytes) -> bytes:
    return struct.pack(">Q", t_us) + frame


def _write(
    path: Path, frames: list[bytes], *, extra: bytes = b"", at: int | None = None
) -> list[int]:
    """Write a tlog; returns each record's byte offset. ``extra`` goes before record ``at``."""
    data = bytearray()
    offsets = []
    for k, frame in enumerate(frames):
        if k == at:
            data += extra
        offsets.append(len(data))
        data += _record(T0_US + k * 50_000, frame)
    path.write_bytes(bytes(data))
    return offsets


@pytest.fixture
def frames() -> list[bytes]:
    return _frames()


def test_frames_are_copied_byte_for_byte_at_the_record_timestamps(tmp_path, frames):
    _write(tmp_path / "flight.tlog", frames)
    report = import_log(tmp_path / "flight.tlog", tmp_path / "out.mcap")
    back = read_back(tmp_path / "out.mcap")
    assert back.frames == [((T0_US + k * 50_000) * 1000, f) for k, f in enumerate(frames)]
    assert report.problems == () and report.warnings == ()
    kinds = [
        "HEARTBEAT" if k % 10 == 9 else ("SYS_STATUS", "ESC_STATUS", "ATTITUDE")[k % 3]
        for k in range(40)
    ]
    assert report.written == Counter(kinds)
    assert report.start_unix_ns == T0_US * 1000
    assert report.end_unix_ns == (T0_US + 39 * 50_000) * 1000
    # the decoded topics keep the senders' own header (system 7 and the GCS 255)
    assert {m["_sysid"] for m in back.messages("HEARTBEAT")} == {255}
    assert back.messages("ESC_STATUS")[0]["rpm"] == [5001, 5001, 5002, 5003]
    assert back.metadata["import_format"] == "tlog"


def test_truncated_last_record_is_reported_and_the_records_before_it_kept(tmp_path, frames):
    offsets = _write(tmp_path / "cut.tlog", frames)
    data = (tmp_path / "cut.tlog").read_bytes()
    (tmp_path / "cut.tlog").write_bytes(data[: offsets[-1] + 8 + 5])  # 5 bytes into the last frame
    report = import_log(tmp_path / "cut.tlog", tmp_path / "out.mcap")
    assert [f for _, f in read_back(tmp_path / "out.mcap").frames] == frames[:-1]
    (problem,) = report.problems
    assert problem.offset == offsets[-1] and problem.length_bytes == 13
    assert "truncated last record" in problem.reason


def test_cut_inside_a_timestamp_is_a_truncated_record_too(tmp_path, frames):
    offsets = _write(tmp_path / "cut.tlog", frames)
    data = (tmp_path / "cut.tlog").read_bytes()
    (tmp_path / "cut.tlog").write_bytes(data[: offsets[-1] + 3])
    report = import_log(tmp_path / "cut.tlog", tmp_path / "out.mcap")
    assert report.messages_written == len(frames) - 1
    assert "truncated last record" in report.problems[0].reason


def test_frame_failing_its_crc_is_counted_and_not_written(tmp_path, frames):
    offsets = _write(tmp_path / "bad.tlog", frames)
    data = bytearray((tmp_path / "bad.tlog").read_bytes())
    data[offsets[12] + 8 + 12] ^= 0x40  # a payload byte of record 12
    (tmp_path / "bad.tlog").write_bytes(bytes(data))
    report = import_log(tmp_path / "bad.tlog", tmp_path / "out.mcap")
    assert [f for _, f in read_back(tmp_path / "out.mcap").frames] == frames[:12] + frames[13:]
    assert [p.offset for p in report.problems] == [offsets[12]]
    assert any("CRC" in s.reason and s.count == 1 for s in report.skipped)


def test_garbage_between_records_is_skipped_with_its_offset_and_length(tmp_path, frames):
    garbage = bytes(range(100, 137))
    offsets = _write(tmp_path / "junk.tlog", frames, extra=garbage, at=20)
    report = import_log(tmp_path / "junk.tlog", tmp_path / "out.mcap")
    assert [f for _, f in read_back(tmp_path / "out.mcap").frames] == frames
    (problem,) = report.problems
    assert problem.offset == offsets[20] - len(garbage) and problem.length_bytes == len(garbage)


def test_frame_of_an_unknown_message_id_is_kept_raw_only(tmp_path, frames):
    # a well-formed MAVLink 2 frame of message id 60123, which the dialect does not define
    payload = b"\x01\x02\x03"
    unknown = (
        bytes([0xFD, len(payload), 0, 0, 9, 7, 1])
        + (60123).to_bytes(3, "little")
        + payload
        + b"\x00\x00"
    )
    _write(tmp_path / "u.tlog", [*frames[:3], unknown, *frames[3:]])
    report = import_log(tmp_path / "u.tlog", tmp_path / "out.mcap")
    back = read_back(tmp_path / "out.mcap")
    assert back.frames[3][1] == unknown
    assert report.written["RAW"] == 1
    assert sum(len(v) for k, v in back.json.items() if k.startswith("/mavlink/")) == len(frames)
    assert any("does not know" in n for n in report.notes)


def test_a_tlog_with_no_readable_record_raises_input_error_naming_file_and_format(tmp_path):
    src = tmp_path / "broken.tlog"
    src.write_bytes(b"\x00" * 8 + b"\xfd" + bytes(range(200)))  # a magic byte, no frame
    with pytest.raises(InputError, match=r"broken\.tlog: tlog: byte 0: no MAVLink record"):
        import_log(src, tmp_path / "out.mcap")
    assert not (tmp_path / "out.mcap").exists()
