"""The real ArduCopter 3.6.7 DataFlash log imported (battery, mission, modes, motor
commands, no rotor speed), and small DataFlash logs written here for what the real one
lacks (ESC and RPM telemetry, no GPS, the ArduCopter 3.4 names CURR and RCOU Ch1..)."""

from __future__ import annotations

import itertools
import re
from datetime import UTC, datetime
from pathlib import Path

import pytest

from tests.importers import DATAFLASH_NAME, Imported, read_back, real_log
from tests.importers.dataflash_synth import fmt_record as _fmt
from tests.importers.dataflash_synth import record as _msg
from uav_energy.importers import ImportReport, import_log
from uav_energy.importers.dataflash import (
    NO_ROTOR_SPEED,
    ROTOR_SPEED_FROM_COMMANDS,
    gps_to_unix_us,
)
from uav_energy.mavlink.dialect import mavlink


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


def test_report_warns_that_rotor_speed_can_come_only_from_the_motor_commands(imported):
    report, _ = imported
    assert ROTOR_SPEED_FROM_COMMANDS in report.warnings and NO_ROTOR_SPEED not in report.warnings
    assert "ESC_TELEMETRY_1_TO_4" not in report.written and "RPM" not in report.written
    assert not any(s.source == "RCOU" for s in report.skipped)


def _outputs(m: dict) -> list[int]:
    return [m[f"servo{k}_raw"] for k in range(1, 17)]


def test_rcou_becomes_servo_output_raw_at_10_hz_with_four_motors_in_the_pwm_range(imported):
    report, log = imported
    servos = log.messages("SERVO_OUTPUT_RAW")
    assert len(servos) == 592  # one per RCOU record
    t = log.times_ns("SERVO_OUTPUT_RAW")
    steps = sorted((b - a) / 1e9 for a, b in itertools.pairwise(t))
    assert steps[len(steps) // 2] == pytest.approx(0.1, abs=0.001)  # RCOU at 10 Hz
    assert {m["port"] for m in servos} == {0}
    motors = [v for m in servos for v in _outputs(m)[:4]]
    assert min(motors) == 982 and max(motors) == 1954  # RC3_MIN 982 (MOT_PWM_MIN 0) .. 2006
    assert {v for m in servos for v in _outputs(m)[4:]} == {0}  # outputs 5-16 unused
    offset_us = int(re.search(r"offset (\d+) us", report.time_base).group(1))
    assert [m["time_usec"] for m in servos] == [tn // 1000 - offset_us for tn in t]  # TimeUS


MOTOR_PARAMS = (
    "MOT_PWM_MIN",
    "MOT_PWM_MAX",
    "MOT_SPIN_MIN",
    "MOT_SPIN_MAX",
    "MOT_SPIN_ARM",
    "MOT_THST_EXPO",
    "MOT_THST_HOVER",
    "MOT_BAT_VOLT_MAX",
    "MOT_BAT_VOLT_MIN",
    "RC3_MIN",
    "RC3_MAX",
    *(f"SERVO{n}_FUNCTION" for n in range(1, 17)),
)
BATTERY_PARAMS = (
    "BATT_CAPACITY",
    "BATT_LOW_MAH",
    "BATT_LOW_VOLT",
    "BATT_CRT_MAH",
    "BATT_CRT_VOLT",
)


def test_motor_and_battery_parameters_go_out_before_the_first_command_and_battery(imported):
    report, log = imported
    parser = mavlink.MAVLink(None)
    order = [parser.decode(bytearray(f)) for _, f in log.frames]
    kinds = [m.get_type() for m in order]
    params = {
        m.param_id: (k, m.param_value) for k, m in enumerate(order) if kinds[k] == "PARAM_VALUE"
    }
    assert set(MOTOR_PARAMS) | set(BATTERY_PARAMS) <= set(params)
    first_servo, first_battery = kinds.index("SERVO_OUTPUT_RAW"), kinds.index("BATTERY_STATUS")
    assert all(params[p][0] < first_servo for p in MOTOR_PARAMS if p != "MOT_THST_HOVER")
    assert all(params[p][0] < first_battery for p in BATTERY_PARAMS)
    values = {p: v for p, (_, v) in params.items()}
    assert [values[f"SERVO{n}_FUNCTION"] for n in range(1, 5)] == [33, 34, 35, 36]  # motors 1-4
    assert (values["MOT_PWM_MIN"], values["MOT_PWM_MAX"]) == (0, 0)  # so RC3_MIN/MAX apply
    assert (values["RC3_MIN"], values["RC3_MAX"]) == (982, 2006)
    assert values["MOT_SPIN_MIN"] == pytest.approx(0.15) and values[
        "MOT_THST_EXPO"
    ] == pytest.approx(0.65)
    assert report.written["PARAM_VALUE"] == report.read["PARM"] == 836  # every PARM record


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


def test_the_real_logs_batt_low_volt_is_never_held_for_its_timer(imported):
    # BATT_LOW_VOLT 13.3 V, BATT_LOW_TIMER 10 s: the crash's sags dip below it for at most
    # 0.4 s, and ArduPilot logged no battery failsafe (ERR) either: no LOW report
    report, log = imported
    assert all(m["charge_state"] == 0 for m in log.messages("BATTERY_STATUS"))
    note = next(n for n in report.notes if n.startswith("low-voltage warning"))
    assert "BATT_LOW_VOLT = 13.30 V for 10 s while armed: never reached" in note
    assert "below the threshold for at most 0.4 s" in note
