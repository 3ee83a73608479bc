"""Damaged inputs: a cut or corrupted copy of a real log imports what can be read, and the
report says where and what; only an input with nothing readable raises InputError (one
line naming the file, the format and the byte offset), and no output is left behind."""

from __future__ import annotations

import random
import struct
import time
from pathlib import Path

import pytest

from tests.importers import DATAFLASH_NAME, ULOG_NAME, Imported, read_back, real_log
from uav_energy.errors import InputError
from uav_energy.importers import ImportReport, import_log

CUTS = (0.10, 0.50, 0.99)
# a reconstructed mission (ULog) keeps the last setpoint of a group, so a cut can change
# its last item; every other type must come out as a prefix of the full import
_NOT_PREFIX = {"/mavlink/MISSION_ITEM_INT", "/mavlink/HOME_POSITION"}


def _full(tmp_path_factory, name: str) -> tuple[Path, ImportReport, Imported]:
    src = real_log(name)
    out = tmp_path_factory.mktemp("full") / "full.mcap"
    return src, import_log(src, out), read_back(out)


@pytest.fixture(scope="module")
def full_ulog(tmp_path_factory):
    return _full(tmp_path_factory, ULOG_NAME)


@pytest.fixture(scope="module")
def full_dataflash(tmp_path_factory):
    return _full(tmp_path_factory, DATAFLASH_NAME)


@pytest.fixture
def full(request, full_ulog, full_dataflash):
    return {"ulog": full_ulog, "dataflash": full_dataflash}[request.param]


def _without_seq(messages: list[tuple[int, dict]]) -> list[tuple[int, dict]]:
    return [(t, {k: v for k, v in obj.items() if k != "_seq"}) for t, obj in messages]


def _timed_import(src: Path, out: Path) -> ImportReport:
    started = time.monotonic()
    report = import_log(src, out)
    assert time.monotonic() - started < 10.0  # never a hang
    return report


@pytest.mark.parametrize("cut", CUTS)
@pytest.mark.parametrize("full", ["ulog", "dataflash"], indirect=True)
def test_a_cut_copy_imports_its_prefix_and_reports_where_it_ends(tmp_path, full, cut):
    src, full_report, full_log = full
    data = src.read_bytes()
    cut_src = tmp_path / f"cut{src.suffix}"
    cut_src.write_bytes(data[: int(len(data) * cut)])
    report = _timed_import(cut_src, tmp_path / "cut.mcap")
    log = read_back(tmp_path / "cut.mcap")

    assert 0 < report.messages_written < full_report.messages_written
    assert report.end_unix_ns < full_report.end_unix_ns
    assert report.duration_s == pytest.approx(
        full_report.duration_s * cut, abs=0.12 * full_report.duration_s
    )
    last = report.problems[-1] if report.format == "dataflash" else report.problems[0]
    assert last.offset is not None and last.offset <= len(cut_src.read_bytes())
    assert any(w in last.reason for w in ("truncated", "past the end"))
    for topic, messages in log.json.items():
        if topic.startswith("/mavlink/") and topic not in _NOT_PREFIX:
            ours = _without_seq(messages)
            assert ours == _without_seq(full_log.json[topic])[: len(ours)], topic


@pytest.mark.parametrize("full", ["ulog", "dataflash"], indirect=True)
def test_a_few_flipped_bytes_lose_little_and_raise_nothing(tmp_path, full):
    src, full_report, _ = full
    data = bytearray(src.read_bytes())
    rng = random.Random(20240611)
    for _ in range(6):
        data[rng.randrange(len(data) // 10, len(data))] ^= 0xFF
    (tmp_path / f"flipped{src.suffix}").write_bytes(bytes(data))
    report = _timed_import(tmp_path / f"flipped{src.suffix}", tmp_path / "out.mcap")
    assert report.messages_written >= 0.9 * full_report.messages_written
    assert report.start_unix_ns == full_report.start_unix_ns


def _ulog_message_offsets(data: bytes) -> list[tuple[int, int]]:
    """(offset, type) of each ULog message header after the 16-byte file header."""
    out, pos = [], 16
    while pos + 3 <= len(data):
        size, kind = struct.unpack_from("<HB", data, pos)
        out.append((pos, kind))
        pos += 3 + size
    return out


def test_a_damaged_ulog_message_header_is_reported_at_its_offset(tmp_path):
    src = real_log(ULOG_NAME)
    data = bytearray(src.read_bytes())
    at = next(
        p
        for p, kind in _ulog_message_offsets(bytes(data))
        if p > len(data) // 2 and kind == ord("D")
    )
    data[at + 2] = 0x00  # message type 0: no such message
    (tmp_path / "bad.ulg").write_bytes(bytes(data))
    report = _timed_import(tmp_path / "bad.ulg", tmp_path / "out.mcap")
    assert report.problems[0].offset == at
    assert "damaged message header" in report.problems[0].reason
    assert report.messages_written > 500  # everything before it


def test_a_damaged_dataflash_record_header_is_skipped_and_reported(tmp_path):
    src = real_log(DATAFLASH_NAME)
    data = bytearray(src.read_bytes())
    at = data.index(b"\xa3\x95", len(data) // 2)
    data[at] = 0x00  # the record's first header byte
    (tmp_path / "bad.bin").write_bytes(bytes(data))
    report = _timed_import(tmp_path / "bad.bin", tmp_path / "out.mcap")
    assert report.problems[0].offset == at
    assert "skipped" in report.problems[0].reason
    assert report.messages_written >= 3040  # one record lost of the 3050 messages


@pytest.mark.parametrize("name", ["empty.ulg", "empty.bin", "empty.tlog", "empty"])
def test_an_empty_file_raises_input_error_naming_it_and_the_accepted_formats(tmp_path, name):
    (tmp_path / name).write_bytes(b"")
    with pytest.raises(InputError) as err:
        import_log(tmp_path / name, tmp_path / "out.mcap")
    message = str(err.value)
    assert message.startswith(f"{tmp_path / name}: the file is empty")
    assert all(f in message for f in ("ULog", "DataFlash", "tlog")) and "\n" not in message
    assert not (tmp_path / "out.mcap").exists()


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("noise.dat", r"noise\.dat: byte 0: not a log format the importer reads"),
        ("noise.ulg", r"noise\.ulg: ulog: byte 0: no data message could be read"),
        ("noise.bin", r"noise\.bin: dataflash: byte 0: no DataFlash record found"),
    ],
)
def test_random_bytes_raise_input_error_naming_file_format_and_offset(tmp_path, name, expected):
    noise = bytearray(random.Random(7).randbytes(200_000))
    noise[8] = 0x00  # not by chance a tlog's first frame magic
    (tmp_path / name).write_bytes(bytes(noise))
    with pytest.raises(InputError, match=expected):
        _timed_import(tmp_path / name, tmp_path / "out.mcap")
    assert not (tmp_path / "out.mcap").exists()


@pytest.mark.parametrize("cut", CUTS)
def test_a_cut_tlog_of_real_traffic_keeps_every_whole_record(tmp_path, full_ulog, cut):
    _, _, log = full_ulog
    records, offsets = bytearray(), []
    for t_ns, frame in log.frames:
        offsets.append(len(records))
        records += struct.pack(">Q", t_ns // 1000) + frame
    end = int(len(records) * cut)
    (tmp_path / "cut.tlog").write_bytes(bytes(records[:end]))
    report = _timed_import(tmp_path / "cut.tlog", tmp_path / "out.mcap")
    whole = sum(1 for k, o in enumerate(offsets) if o + 8 + len(log.frames[k][1]) <= end)
    assert read_back(tmp_path / "out.mcap").frames == log.frames[:whole]
    if whole < len(offsets) and offsets[whole] < end:
        assert report.problems[-1].offset == offsets[whole]
        assert "truncated last record" in report.problems[-1].reason
