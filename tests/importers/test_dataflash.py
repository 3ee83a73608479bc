"""The real ArduCopter 3.6.7 DataFlash log imported (battery, mission, modes, no rotor speed),
and a small DataFlash log written here for what the real one lacks (ESC and RPM telemetry,
no GPS)."""

from __future__ import annotations

import itertools
import struct
from datetime import UTC, datetime
from pathlib import Path

import pytest

from tests.importers import DATAFLASH_NAME, Imported, read_back, real_log
from uav_energy.importers import ImportReport, import_log
from uav_energy.importers.dataflash import NO_ROTOR_SPEED, gps_to_unix_us


@pytest.fixture(scope="module")
def imported(tmp_path_factory) -> tuple[ImportReport, Imported]:
    out = tmp_path_factory.mktemp("dataflash") / "ap.mcap"
    return import_log(real_log(DATAFLASH_NAME), out), read_back(out)


def test_battery_status_matches_the_log(imported):
    _, log = imported
    bats = log.messages("BATTERY_STATUS")
    assert len(bats) == 592
    volts = [m["voltages"][0] / 1000 for m in bats]
    amps = [m["current_battery"] / 100 for m in bats]
    assert min(volts) == pytest.approx(12.3, abs=0.05) and max(volts) == pytest.approx(
        16.4, abs=0.05
    )
    assert min(amps) == pytest.approx(0.0, abs=0.01) and max(amps) == pytest.approx(45.1, abs=0.05)
    assert bats[-1]["current_consumed"] == pytest.approx(226.6, abs=1)  # CurrTot, mAh
    assert bats[-1]["energy_consumed"] == pytest.approx(3.317 * 36, abs=1)  # EnrgTot Wh -> hJ
    assert bats[-1]["battery_remaining"] == 99  # 1 - 226.6 / BATT_CAPACITY 20000
    assert len(log.messages("SYS_STATUS")) == 592


def test_log_spans_80_5_s_from_a_gps_time_base_in_march_2019(imported):
    report, _ = imported
    assert report.source_duration_s == pytest.approx(80.5, abs=0.1)
    assert report.duration_s == pytest.approx(80.5, abs=0.1)
    assert report.time_base.startswith("GPS: first GPS with a 3D fix (GWk 2044")
    start = datetime.fromtimestamp(report.start_unix_ns / 1e9, UTC)
    assert start.isoformat(timespec="seconds") == "2019-03-13T12:37:00+00:00"


def test_mission_is_home_plus_nine_items_with_the_readme_commands(imported):
    report, log = imported
    items = log.messages("MISSION_ITEM_INT")
    assert [m["seq"] for m in items] == list(range(10))
    assert [m["command"] for m in items] == [16, 16] + [19] * 7 + [20]  # waypoint, loiters, RTL
    home, first = items[0], items[1]
    assert home["frame"] == 5 and home["z"] == pytest.approx(913.54, abs=0.01)  # AMSL
    assert first["frame"] == 6 and first["z"] == 30.0  # GLOBAL_RELATIVE_ALT_INT
    assert [m["z"] for m in items[2:9]] == [30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0]
    assert all(m["param1"] == 30.0 for m in items[2:9])  # loiter 30 s
    assert any("MISSION_COUNT 10" in n for n in report.notes)
    assert any(
        s.source == "CMD" and s.count == 2 and "re-logged" in s.reason for s in report.skipped
    )


def test_report_warns_that_there_is_no_rotor_speed(imported):
    report, _ = imported
    assert NO_ROTOR_SPEED in report.warnings
    assert "ESC_TELEMETRY_1_TO_4" not in report.written and "RPM" not in report.written
    assert any(s.source == "RCOU" and "not rotor speed" in s.reason for s in report.skipped)


def test_heartbeats_at_1_hz_follow_the_flight_modes(imported):
    _, log = imported
    beats = log.messages("HEARTBEAT")
    t = log.times_ns("HEARTBEAT")
    steps = [(b - a) / 1e9 for a, b in itertools.pairwise(t)]
    # 1 s apart, except across the log's one long gap (no records from 74.8 to 90.6 s)
    assert [s for s in steps if s != 1.0] == [pytest.approx(16.0, abs=0.1)]
    modes = [m["custom_mode"] for m in beats]
    assert list(dict.fromkeys(modes)) == [0, 2, 5, 3]  # Stabilize, AltHold, Loiter, Auto
    assert {(m["type"], m["autopilot"]) for m in beats} == {(2, 3)}


def test_home_comes_from_orgn_and_positions_from_pos(imported):
    _, log = imported
    homes = log.messages("HOME_POSITION")
    assert [h["altitude"] for h in homes] == [913540, 912950]  # set again on arming
    pos = log.messages("GLOBAL_POSITION_INT")
    assert len(pos) == 592 and all(abs(p["lat"] - 130_658_000) < 5_000 for p in pos)


def test_gps_week_and_ms_become_unix_time_less_the_leap_seconds():
    # GPS week 2044, 304639 s: 2019-03-13T12:37:19 GPS time = 12:37:01 UTC (18 s)
    assert gps_to_unix_us(2044, 304_639_000) == 1_552_480_621_000_000
    # before 2017-01-01 the offset was 17 s, before 2015-07-01 16 s
    week_2016 = (1_467_331_200 - 315_964_800) // 604_800  # a week in July 2016
    t = gps_to_unix_us(week_2016, 0)
    assert t == (315_964_800 + week_2016 * 604_800 - 17) * 1_000_000


# --- a DataFlash log written here -------------------------------------------------------

_STRUCT = {"Q": "Q", "B": "B", "f": "f", "H": "H", "I": "I", "M": "B"}


def _fmt(type_id: int, name: str, fmt: str, columns: str) -> bytes:
    length = 3 + struct.calcsize("<" + "".join(_STRUCT[c] for c in fmt))
    body = struct.pack(
        "<BB4s16s64s", type_id, length, name.encode(), fmt.encode(), columns.encode()
    )
    return b"\xa3\x95\x80" + body


def _msg(type_id: int, fmt: str, *values: float) -> bytes:
    return bytes([0xA3, 0x95, type_id]) + struct.pack(
        "<" + "".join(_STRUCT[c] for c in fmt), *values
    )


def _synthetic_log(path: Path) -> None:
    """Two seconds of an ArduPilot-like log with ESC telemetry (4.x style, one ESC message
    per motor with an Instance), RPM, BAT and MODE, and no GPS."""
    data = bytearray()
    data += _fmt(0x81, "ESC", "QBffffH", "TimeUS,Instance,RPM,Volt,Curr,Temp,CTot")
    data += _fmt(0x82, "RPM", "Qff", "TimeUS,rpm1,rpm2")
    data += _fmt(0x83, "BAT", "Qfff", "TimeUS,Volt,Curr,CurrTot")
    data += _fmt(0x84, "MODE", "QMBB", "TimeUS,Mode,ModeNum,Rsn")
    data += _msg(0x84, "QMBB", 1_000_000, 5, 5, 1)
    for k in range(20):
        t = 1_000_000 + k * 100_000
        for motor in range(4):
            data += _msg(
                0x81, "QBffffH", t + motor, motor, 5000 + 10 * motor + k, 15.5, 10.25, 41.0, 20 + k
            )
        data += _msg(0x82, "Qff", t + 10, 4321.0, -1.0)
        data += _msg(0x83, "Qfff", t + 20, 15.5, 41.0, 20.0 + k)
    path.write_bytes(bytes(data))


def test_esc_telemetry_is_grouped_by_instance_into_esc_telemetry_1_to_4(tmp_path):
    _synthetic_log(tmp_path / "esc.bin")
    report = import_log(tmp_path / "esc.bin", tmp_path / "out.mcap")
    log = read_back(tmp_path / "out.mcap")
    escs = log.messages("ESC_TELEMETRY_1_TO_4")
    assert len(escs) == 20
    assert escs[3]["rpm"] == [5003, 5013, 5023, 5033]
    assert escs[3]["voltage"] == [1550] * 4 and escs[3]["current"] == [1025] * 4  # cV, cA
    assert escs[3]["temperature"] == [41] * 4 and escs[3]["totalcurrent"] == [23] * 4
    assert escs[3]["count"] == [4] * 4
    assert [m["rpm1"] for m in log.messages("RPM")] == [4321.0] * 20
    assert NO_ROTOR_SPEED not in report.warnings


def test_a_log_without_gps_falls_back_to_boot_time_with_a_warning(tmp_path):
    _synthetic_log(tmp_path / "nogps.bin")
    report = import_log(tmp_path / "nogps.bin", tmp_path / "out.mcap")
    assert report.time_base.startswith("fallback: Unix 0 + time since boot")
    assert any("no GPS message with a 3D fix" in w for w in report.warnings)
    assert report.start_unix_ns == 1_000_000 * 1000  # TimeUS 1 s -> 1970-01-01T00:00:01Z
    assert report.problems == ()
