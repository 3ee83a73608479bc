"""import_log picks the importer by the file's first bytes, not its name; bad paths are
InputErrors in one line."""

from __future__ import annotations

import shutil
import struct

import pytest

from tests.importers import DATAFLASH_NAME, ULOG_NAME, read_back, real_log
from uav_energy.errors import InputError
from uav_energy.importers import detect_format, import_log
from uav_energy.mavlink.dialect import mavlink


def _tlog_bytes() -> bytes:
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    frame = bytes(mavlink.MAVLink_heartbeat_message(2, 3, 0, 0, 4, 3).pack(mav))
    return b"".join(struct.pack(">Q", 1_700_000_000_000_000 + k) + frame for k in range(3))


def test_a_ulog_renamed_bin_still_imports_as_ulog(tmp_path):
    shutil.copyfile(real_log(ULOG_NAME), tmp_path / "flight.bin")
    assert detect_format(tmp_path / "flight.bin") == ("ulog", "magic bytes")
    report = import_log(tmp_path / "flight.bin", tmp_path / "out.mcap")
    assert report.format == "ulog" and report.written["ESC_STATUS"] == 127
    assert not any("extension" in w for w in report.warnings)
    assert read_back(tmp_path / "out.mcap").metadata["import_detected_by"] == "magic bytes"


def test_a_dataflash_log_renamed_tlog_still_imports_as_dataflash(tmp_path):
    shutil.copyfile(real_log(DATAFLASH_NAME), tmp_path / "flight.tlog")
    assert detect_format(tmp_path / "flight.tlog") == ("dataflash", "magic bytes")


def test_a_tlog_named_ulg_imports_as_tlog(tmp_path):
    (tmp_path / "telemetry.ulg").write_bytes(_tlog_bytes())
    report = import_log(tmp_path / "telemetry.ulg", tmp_path / "out.mcap")
    assert report.format == "tlog" and report.written == {"HEARTBEAT": 3}


def test_the_extension_decides_only_when_the_magic_bytes_say_nothing_and_a_warning_says_so(
    tmp_path,
):
    data = bytearray(_tlog_bytes())
    data[8] = 0x00  # the first record's frame is damaged: no magic byte where it should be
    (tmp_path / "damaged.tlog").write_bytes(bytes(data))
    assert detect_format(tmp_path / "damaged.tlog") == ("tlog", "extension")
    report = import_log(tmp_path / "damaged.tlog", tmp_path / "out.mcap")
    assert report.written == {"HEARTBEAT": 2}
    assert any("magic bytes" in w and ".tlog" in w for w in report.warnings)


def test_unknown_content_names_the_file_its_first_bytes_and_the_accepted_formats(tmp_path):
    (tmp_path / "notes.txt").write_text("these are not the logs you are looking for\n")
    with pytest.raises(InputError) as err:
        detect_format(tmp_path / "notes.txt")
    text = str(err.value)
    assert "notes.txt: byte 0: not a log format" in text and "74 68 65 73" in text
    assert "PX4 ULog" in text and "ArduPilot DataFlash" in text and "telemetry log" in text


def test_a_missing_source_or_an_unwritable_output_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="cannot read the log"):
        import_log(tmp_path / "missing.ulg", tmp_path / "out.mcap")
    (tmp_path / "t.tlog").write_bytes(_tlog_bytes())
    with pytest.raises(InputError, match=r"the folder .* does not exist"):
        import_log(tmp_path / "t.tlog", tmp_path / "no" / "such" / "dir" / "out.mcap")
    with pytest.raises(InputError, match=r"is the input .* writing it would destroy the input"):
        import_log(tmp_path / "t.tlog", tmp_path / "t.tlog")
