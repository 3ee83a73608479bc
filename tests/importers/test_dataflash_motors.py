"""DataFlash logs written here: motor commands (RCOU, under the column names of 3.5+ and of
3.3-3.4) become SERVO_OUTPUT_RAW at their record's time; the battery record of ArduCopter
3.4 and older (CURR, volts and amps as integers of hundredths) becomes exactly what the
same values logged as BAT do; the ESC records without rotor speed are named as such."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.importers import read_back
from tests.importers.dataflash_synth import (
    PARM_FMT,
    fmt_record,
    parm,
    record,
    sagging_battery_log,
)
from uav_energy.importers import import_log
from uav_energy.importers.dataflash import NO_ROTOR_SPEED, ROTOR_SPEED_FROM_COMMANDS

RCOU_14 = ("QHHHHHHHHHHHHHH", "TimeUS," + ",".join(f"C{n}" for n in range(1, 15)))
RCOU_34 = ("Qhhhhhhhhhhhh", "TimeUS," + ",".join(f"Ch{n}" for n in range(1, 13)))


def _rcou_log(path: Path, fmt: str, columns: str, count: int) -> list[tuple[int, list[int]]]:
    """``count`` RCOU records 100 ms apart from TimeUS 2 s, after the parameters; returns
    (TimeUS, outputs) of each."""
    data = bytearray(PARM_FMT + fmt_record(0x88, "RCOU", fmt, columns))
    data += parm(1_000_000, "MOT_PWM_MIN", 1000.0) + parm(1_000_010, "SERVO1_FUNCTION", 33.0)
    written = []
    for k in range(count):
        t = 2_000_000 + k * 100_000
        outputs = [1100 + 10 * k + m for m in range(4)] + [0] * (len(fmt) - 5)
        written.append((t, outputs))
        data += record(0x88, fmt, t, *outputs)
    path.write_bytes(bytes(data))
    return written


def _outputs(m: dict) -> list[int]:
    return [m[f"servo{k}_raw"] for k in range(1, 17)]


@pytest.mark.parametrize(("fmt", "columns"), [RCOU_14, RCOU_34], ids=["C1-C14", "Ch1-Ch12"])
def test_each_rcou_record_is_one_servo_output_raw_with_its_values_at_its_time(
    tmp_path, fmt, columns
):
    written = _rcou_log(tmp_path / "rcou.bin", fmt, columns, 12)
    report = import_log(tmp_path / "rcou.bin", tmp_path / "out.mcap")
    log = read_back(tmp_path / "out.mcap")
    servos = log.messages("SERVO_OUTPUT_RAW")
    outputs = len(fmt) - 1
    assert [_outputs(m) for m in servos] == [v + [0] * (16 - outputs) for _, v in written]
    assert [m["time_usec"] for m in servos] == [t for t, _ in written]
    assert log.times_ns("SERVO_OUTPUT_RAW") == [t * 1000 for t, _ in written]  # no GPS: boot time
    assert {m["port"] for m in servos} == {0}
    assert ROTOR_SPEED_FROM_COMMANDS in report.warnings and NO_ROTOR_SPEED not in report.warnings


def test_the_parameters_go_out_before_the_first_motor_command(tmp_path):
    _rcou_log(tmp_path / "rcou.bin", *RCOU_14, 3)
    import_log(tmp_path / "rcou.bin", tmp_path / "out.mcap")
    log = read_back(tmp_path / "out.mcap")
    params = {m["param_id"]: m["param_value"] for m in log.messages("PARAM_VALUE")}
    assert params == {"MOT_PWM_MIN": 1000.0, "SERVO1_FUNCTION": 33.0}
    assert max(log.times_ns("PARAM_VALUE")) < min(log.times_ns("SERVO_OUTPUT_RAW"))


def test_a_log_with_no_esc_rpm_nor_rcou_warns_that_rotor_speed_is_unavailable(tmp_path):
    data = fmt_record(0x83, "BAT", "Qfff", "TimeUS,Volt,Curr,CurrTot")
    data += record(0x83, "Qfff", 1_000_000, 15.5, 41.0, 20.0)
    (tmp_path / "bat.bin").write_bytes(data)
    report = import_log(tmp_path / "bat.bin", tmp_path / "out.mcap")
    assert NO_ROTOR_SPEED in report.warnings and "SERVO_OUTPUT_RAW" not in report.written


# --- CURR: the battery before ArduCopter 3.6 -----------------------------------------------

_PACK = [(16.38, 0.52, 0.6), (15.91, 31.47, 80.25), (12.32, 45.1, 226.6)]  # V, A, mAh


def _battery_log(path: Path, name: str) -> None:
    """Three battery records, as ArduCopter 3.4 logs them (``CURR``: Volt and Curr int16 in
    hundredths, Vcc mV, CurrTot float mAh, Volt2) or as 3.6 does (``BAT``: floats)."""
    data = bytearray(PARM_FMT + parm(500_000, "BATT_CAPACITY", 5200.0))
    if name == "CURR":
        data += fmt_record(0x95, "CURR", "QhhhHfh", "TimeUS,Throttle,Volt,Curr,Vcc,CurrTot,Volt2")
        for k, (volts, amps, mah) in enumerate(_PACK):
            cv, ca = round(volts * 100), round(amps * 100)
            data += record(0x95, "QhhhHfh", 1_000_000 * (k + 1), 500, cv, ca, 5012, mah, 0)
    else:
        data += fmt_record(0x95, "BAT", "Qfff", "TimeUS,Volt,Curr,CurrTot")
        for k, (volts, amps, mah) in enumerate(_PACK):
            data += record(0x95, "Qfff", 1_000_000 * (k + 1), volts, amps, mah)
    path.write_bytes(bytes(data))


def test_a_curr_record_becomes_the_battery_status_and_sys_status_a_bat_record_does(tmp_path):
    logs = {}
    for name in ("CURR", "BAT"):
        _battery_log(tmp_path / f"{name}.bin", name)
        report = import_log(tmp_path / f"{name}.bin", tmp_path / f"{name}.mcap")
        assert report.written["BATTERY_STATUS"] == 3 and report.written["SYS_STATUS"] == 3
        logs[name] = read_back(tmp_path / f"{name}.mcap")
    for kind in ("BATTERY_STATUS", "SYS_STATUS"):
        curr = [(t, _no_seq(m)) for t, m in logs["CURR"].json[f"/mavlink/{kind}"]]
        bat = [(t, _no_seq(m)) for t, m in logs["BAT"].json[f"/mavlink/{kind}"]]
        assert curr == bat
    last = logs["CURR"].messages("BATTERY_STATUS")[-1]
    assert last["voltages"][0] == 12320 and last["current_battery"] == 4510  # mV, cA
    assert last["current_consumed"] == 227 and last["battery_remaining"] == 96  # of 5200 mAh
    assert last["energy_consumed"] == -1 and last["temperature"] == 32767  # not logged


def _no_seq(m: dict) -> dict:
    return {k: v for k, v in m.items() if k != "_seq"}


def test_esc_records_without_rotor_speed_are_skipped_saying_so(tmp_path):
    data = fmt_record(0x90, "EDT2", "QBBBB", "TimeUS,Instance,Stress,MaxStress,Status")
    data += fmt_record(0x91, "ESCX", "QBBBHB", "TimeUS,Instance,inpct,outpct,flags,Pwr")
    data += fmt_record(0x83, "BAT", "Qfff", "TimeUS,Volt,Curr,CurrTot")
    data += record(0x90, "QBBBB", 1_000_000, 0, 40, 3, 1)
    data += record(0x91, "QBBBHB", 1_000_100, 0, 50, 48, 0, 45)
    data += record(0x83, "Qfff", 1_000_200, 15.5, 41.0, 20.0)
    (tmp_path / "edt.bin").write_bytes(data)
    report = import_log(tmp_path / "edt.bin", tmp_path / "out.mcap")
    reasons = {s.source: s.reason for s in report.skipped}
    assert "no rotor speed" in reasons["EDT2"] and "no rotor speed" in reasons["ESCX"]
    assert NO_ROTOR_SPEED in report.warnings


def test_arducopters_battery_failsafe_error_is_the_charge_state_from_then_on(tmp_path):
    """ERR subsystem 6 (FAILSAFE_BATT), code 1 at 3 s, resolved (code 0) at 4 s: the
    BATTERY_STATUS between them says LOW, the others UNDEFINED (the monitor's truth of the
    vehicle's own low-battery level)."""
    data = bytearray(fmt_record(0x83, "BAT", "Qfff", "TimeUS,Volt,Curr,CurrTot"))
    data += fmt_record(0x84, "ERR", "QBB", "TimeUS,Subsys,ECode")
    for k in range(50):
        t = 1_000_000 + k * 100_000
        if t == 3_000_000:
            data += record(0x84, "QBB", t, 6, 1)
        if t == 4_000_000:
            data += record(0x84, "QBB", t, 6, 0)
        if t == 3_500_000:
            data += record(0x84, "QBB", t, 5, 1)  # another subsystem: not the battery's
        data += record(0x83, "Qfff", t, 15.0, 10.0, k * 0.3)
    (tmp_path / "fs.bin").write_bytes(bytes(data))
    import_log(tmp_path / "fs.bin", tmp_path / "out.mcap")
    log = read_back(tmp_path / "out.mcap")
    states = [m["charge_state"] for m in log.messages("BATTERY_STATUS")]
    times = [t // 1000 for t in log.times_ns("BATTERY_STATUS")]
    low = [t for t, s in zip(times, states, strict=True) if s == 2]
    assert low and min(low) == 3_000_000 and max(low) < 4_000_000
    assert all(s == 0 for t, s in zip(times, states, strict=True) if t not in low)


def test_the_first_accelerometer_goes_out_as_40_ms_means_in_highres_imu(tmp_path):
    """IMU at 400 Hz (instance 0 and 1): HIGHRES_IMU at 25 Hz from instance 0 alone, each
    the mean of its window (the thrust rung's input)."""
    data = bytearray(fmt_record(0x86, "IMU", "QBfff", "TimeUS,I,AccX,AccY,AccZ"))
    for k in range(400):  # 1 s
        t = 1_000_000 + k * 2_500
        data += record(0x86, "QBfff", t, 0, 0.1, -0.2, -9.8 + (0.5 if k % 2 else -0.5))
        data += record(0x86, "QBfff", t, 1, 5.0, 5.0, 5.0)  # the second IMU: not used
    (tmp_path / "imu.bin").write_bytes(bytes(data))
    import_log(tmp_path / "imu.bin", tmp_path / "out.mcap")
    imu = read_back(tmp_path / "out.mcap").messages("HIGHRES_IMU")
    assert 24 <= len(imu) <= 25
    for m in imu:
        assert m["xacc"] == pytest.approx(0.1, abs=1e-6)
        assert m["yacc"] == pytest.approx(-0.2, abs=1e-6)
        assert m["zacc"] == pytest.approx(-9.8, abs=0.05)  # the vibration averaged out
        assert m["fields_updated"] == 0b111


def _low_times_s(path: Path, tmp_path: Path) -> tuple[list[float], object]:
    report = import_log(path, tmp_path / "out.mcap")
    log = read_back(tmp_path / "out.mcap")
    states = [m["charge_state"] for m in log.messages("BATTERY_STATUS")]
    times = [(t // 1000 - 1_000_000) / 1e6 for t in log.times_ns("BATTERY_STATUS")]
    return [t for t, s in zip(times, states, strict=True) if s == 2], report


def test_batt_low_volt_held_for_the_low_timer_becomes_charge_state_low_latched(tmp_path):
    # 14.5 V falling 0.1 V/s: below 14.0 V from 5 s; ArduPilot's BATT_LOW_TIMER (10 s by
    # default) later, at 15 s, the failsafe's first level: LOW from then on (latched)
    path = tmp_path / "sag.bin"
    sagging_battery_log(path, lambda t: 14.5 - 0.1 * t if t < 20 else 14.5)  # recovers at 20 s
    low, report = _low_times_s(path, tmp_path)
    assert low and min(low) == pytest.approx(15.1, abs=0.11)
    assert max(low) == pytest.approx(29.9, abs=0.11)  # latched after the recovery at 20 s
    assert any("BATT_LOW_VOLT = 14.00 V for 10 s" in n and "first at" in n for n in report.notes)


def test_a_sag_shorter_than_the_low_timer_and_a_sag_while_disarmed_are_no_report(tmp_path):
    path = tmp_path / "short.bin"
    # 3 s below 14.0 V (a sag under load), with BATT_LOW_TIMER 5 s
    sagging_battery_log(
        path, lambda t: 13.5 if 10 <= t < 13 else 15.0, params=(("BATT_LOW_TIMER", 5),)
    )
    low, report = _low_times_s(path, tmp_path)
    assert not low
    assert any("below the threshold for at most 2.9 s" in n for n in report.notes)
    # below it for 20 s while disarmed, armed only for the last 8 s of it
    path = tmp_path / "disarmed.bin"
    sagging_battery_log(path, lambda t: 13.5 if t < 20 else 15.0, armed_at_us=13_000_000)
    low, _ = _low_times_s(path, tmp_path)
    assert not low


def test_a_resting_voltage_threshold_is_not_replayed_and_the_report_says_so(tmp_path):
    path = tmp_path / "resting.bin"
    sagging_battery_log(path, lambda t: 12.0, params=(("BATT_FS_VOLTSRC", 1),))
    low, report = _low_times_s(path, tmp_path)
    assert not low
    assert any("resting voltage" in n and "not reproduced" in n for n in report.notes)
