"""A Betaflight flight's frames (as orangebox hands them over, built here) -> MAVLink: the
unit conversions, the window means, the motor-command mapping, the consumed-charge
integral, GPS and the header's date, exactly, without orangebox."""

from __future__ import annotations

import math
from typing import Any

import pytest

from uav_energy.importers.blackbox_flight import GPS_FIELDS, flight_columns
from uav_energy.importers.blackbox_mavlink import write_flight
from uav_energy.importers.report import Progress, ReportBuilder
from uav_energy.mavlink.recorder import FrameRecorder

HEADERS: dict[str, Any] = {
    "Firmware revision": "Betaflight 4.5.1 (77d01ba3b) STM32F405",
    "Log start datetime": "2024-09-02T14:33:55.000+00:00",
    "motor_poles": 14,
    "motorOutput": [158, 2047],
    "vbatcellvoltage": [330, 350, 430],
    "currentSensor": [0, 400],
}
COLUMNS = (
    "time",
    "vbatLatest",
    "amperageLatest",
    "motor[0]",
    "motor[1]",
    "motor[2]",
    "motor[3]",
    "eRPM[0]",
    "eRPM[1]",
    "eRPM[2]",
    "eRPM[3]",
    "flightModeFlags",
    *GPS_FIELDS,
)
T0_US = 30_000_000


def _rows(seconds: float = 2.0, gps: bool = True) -> list[tuple[Any, ...]]:
    """1 kHz frames: 12.00 V, 36.00 A, motors at the bottom, top and middle of motorOutput,
    eRPM fields 1000 (100 000 eRPM); GPS at 10 Hz: 1e-6 deg north and 0.1 m up a fix, 2.5 m/s
    on a course of 90.0 deg (as logged: degE7, 0.1 m, cm/s, 0.1 deg)."""
    rows = []
    for i in range(int(seconds * 1000)):
        fix = i // 100
        gps_values: tuple[Any, ...] = (
            (10, 473_565_835 + 10 * fix, 85_189_385, 4_200 + fix, 250, 900)
            if gps
            else ("",) * len(GPS_FIELDS)
        )
        rows.append(
            (
                T0_US + 1000 * i,
                1200,
                3600,
                158,
                2047,
                1102.5,
                0,
                1000,
                1000,
                1000,
                1000,
                4,
                *gps_values,
            )
        )
    return rows


def _convert(rows, headers=HEADERS):
    report = ReportBuilder(source="synthetic.bbl", format="betaflight", output="out.mcap")
    flight = flight_columns(2, headers, COLUMNS, rows, report)
    sent: list[tuple[int, Any]] = []

    class Sink:
        def write_mavlink(self, frame, msg, log_time_ns, *, decoded=True, publish_time_ns=None):
            sent.append((log_time_ns, msg))

    write_flight(flight, 4, FrameRecorder(Sink()), report, Progress(None))
    by_type: dict[str, list[tuple[int, Any]]] = {}
    for t, msg in sent:
        by_type.setdefault(msg.get_type(), []).append((t, msg))
    return report, by_type, sent


def test_erpm_becomes_mechanical_rpm_with_the_pole_pairs():
    _, msgs, _ = _convert(_rows())
    escs = [m for _, m in msgs["ESC_STATUS"]]
    assert len(escs) == 100  # 2 s in 20 ms windows
    # 1000 x 100 eRPM / (14 poles / 2) = 14 285.7 rpm
    assert all(m.rpm == [14286] * 4 for m in escs)
    assert all(math.isnan(v) for m in escs for v in m.voltage)  # not logged per ESC


def test_motor_commands_map_motor_output_onto_1000_to_2000_us():
    _, msgs, _ = _convert(_rows())
    m = msgs["SERVO_OUTPUT_RAW"][0][1]
    # 158 -> 1000, 2047 -> 2000, the middle (1102.5) -> 1500, 0 (stopped) -> 1000
    assert (m.servo1_raw, m.servo2_raw, m.servo3_raw, m.servo4_raw) == (1000, 2000, 1500, 1000)


def test_battery_voltage_current_and_the_integrated_charge():
    report, msgs, _ = _convert(_rows())
    bats = [m for _, m in msgs["BATTERY_STATUS"]]
    assert len(bats) == 20  # 10 Hz
    assert {m.voltages[0] for m in bats} == {12000} and {m.current_battery for m in bats} == {3600}
    # 36 A for 1.999 s (the last frame's current counts from the next frame on) = 19.99 mAh
    assert bats[-1].current_consumed == 20
    assert bats[0].current_consumed == round(36 * 0.099 / 3.6)  # the first window's 99 ms
    assert any("integrated from amperageLatest" in n for n in report.notes)
    assert not any(
        "current-sensor scale" in w for w in report.warnings
    )  # 400: Betaflight's default


def test_gps_becomes_global_position_int_at_each_fix():
    _, msgs, _ = _convert(_rows())
    pos = [m for _, m in msgs["GLOBAL_POSITION_INT"]]
    assert len(pos) == 20  # one per new GPS value, 10 Hz
    assert pos[0].lat == 473_565_835 and pos[0].lon == 85_189_385
    assert pos[-1].lat == 473_565_835 + 190
    assert pos[0].alt == 420_000 and pos[-1].relative_alt == 1_900  # 0.1 m units
    # 2.5 m/s on a course of 90.0 deg: east
    assert abs(pos[0].vx) <= 1 and pos[0].vy == 250 and pos[0].hdg == 9_000


def test_the_headers_date_sets_the_time_base_and_system_time():
    report, msgs, sent = _convert(_rows())
    start_ns = 1_725_287_635_000_000_000  # 2024-09-02T14:33:55Z
    assert sent[0][0] == start_ns and report.time_base.startswith("header 'Log start datetime'")
    times = msgs["SYSTEM_TIME"]
    assert times[0][1].time_unix_usec == start_ns // 1000 and len(times) == 2
    assert [t for t, _ in sent] == sorted(t for t, _ in sent)  # in time order


def test_no_gps_values_no_position_and_no_date_the_fallback_time_base():
    headers = {**HEADERS, "Log start datetime": "0000-01-01T00:00:00.000+00:00"}
    report, msgs, sent = _convert(_rows(gps=False), headers)
    assert "GLOBAL_POSITION_INT" not in msgs and "SYSTEM_TIME" not in msgs
    assert sent[0][0] == T0_US * 1000 and report.time_base.startswith("fallback")
    assert any("no date" in w for w in report.warnings)


def test_another_firmware_keeps_the_rotor_speed_and_drops_fields_of_unknown_units():
    headers = {**HEADERS, "Firmware revision": "INAV 7.1.0 (abc) MATEKF405"}
    report, msgs, _ = _convert(_rows(), headers)
    assert "ESC_STATUS" in msgs
    assert "BATTERY_STATUS" not in msgs and "GLOBAL_POSITION_INT" not in msgs
    assert any("INAV 7.1.0" in w and "not converted" in w for w in report.warnings)


def test_frames_going_back_in_time_are_dropped_and_counted():
    rows = _rows(0.5)
    rows[100] = (rows[100][0] - 50_000, *rows[100][1:])
    report, msgs, _ = _convert(rows)
    skipped = {(s.source, s.reason): s.count for s in report.build({}).skipped}
    assert (
        skipped[
            ("main frames (I, P)", "time not after the previous frame's, or before boot (damaged)")
        ]
        == 1
    )
    assert len(msgs["ESC_STATUS"]) == 25


@pytest.mark.parametrize("poles", [None, 0, 13])
def test_a_missing_or_odd_pole_count_falls_back_to_14_with_a_warning(poles):
    headers = {k: v for k, v in HEADERS.items() if k != "motor_poles"}
    if poles is not None:
        headers["motor_poles"] = poles
    report, msgs, _ = _convert(_rows(0.1), headers)
    assert msgs["ESC_STATUS"][0][1].rpm == [14286] * 4
    assert any("14 assumed" in w for w in report.warnings)


def _sagging(volts_at: Any, seconds: float = 4.0) -> list[tuple[Any, ...]]:
    """The frames of :func:`_rows` with vbatLatest (0.01 V) from ``volts_at(i)``."""
    return [(r[0], volts_at(i), *r[2:]) for i, r in enumerate(_rows(seconds, gps=False))]


def _low_states(rows, headers=HEADERS) -> tuple[ReportBuilder, list[tuple[float, bool]]]:
    """The report, and (s since the first frame, charge state LOW) of each BATTERY_STATUS
    (the first is stamped with its window's last frame, 0.099 s)."""
    report, msgs, _ = _convert(rows, headers)
    bats = msgs["BATTERY_STATUS"]
    t0 = bats[0][0] - 99_000_000
    return report, [((t - t0) / 1e9, m.charge_state == LOW) for t, m in bats]


LOW = 2  # MAV_BATTERY_CHARGE_STATE_LOW


def test_betaflights_low_voltage_warning_becomes_charge_state_low():
    # a 3S pack (first vbat 12.0 V // 4.30 V + 1 = 3 cells) falling from 12.0 V by 0.5 V/s:
    # the warning (3 x 3.50 = 10.50 V) is reached at 3.0 s, and it holds while below
    report, states = _low_states(_sagging(lambda i: 1200 if i < 1 else round(1200 - 0.05 * i)))
    assert [s for _, s in states[:29]] == [False] * 29
    first = next(t for t, s in states if s)
    assert first == pytest.approx(3.0, abs=0.11)
    assert all(s for t, s in states if t > first)
    assert any("3 cells x 3.50 V = 10.50 V" in n and "first at" in n for n in report.notes)


def test_the_warning_goes_off_above_the_warning_voltage_and_names_a_pack_that_never_sags():
    # a sag under load below 10.50 V from 1 s to 2 s, then back at 11 V
    report, states = _low_states(
        _sagging(lambda i: 1200 if i < 1 else (1040 if 1000 <= i < 2000 else 1100))
    )
    low = [t for t, s in states if s]
    assert low and min(low) == pytest.approx(1.1, abs=0.11) and max(low) < 2.11
    report, states = _low_states(_sagging(lambda i: 1200))
    assert not any(s for _, s in states)
    assert any(
        "never reached (the lowest 100 ms mean voltage is 12.00 V)" in n for n in report.notes
    )


def test_the_headers_hysteresis_and_duration_delay_the_warning():
    headers = {**HEADERS, "vbathysteresis": 10, "vbat_duration_for_warning": 5}  # 0.1 V, 0.5 s
    # steps to 10.45 V at 1 s (above 10.50 - 0.10 V: no warning), to 10.30 V at 2 s: on 0.5 s later
    rows = _sagging(lambda i: 1200 if i < 1 else (1045 if i < 2000 else 1030))
    _, states = _low_states(rows, headers)
    first = next(t for t, s in states if s)
    assert first == pytest.approx(2.6, abs=0.11)


def test_without_a_warning_cell_voltage_there_is_no_warning_and_the_report_says_so():
    headers = {k: v for k, v in HEADERS.items() if k != "vbatcellvoltage"}
    report, states = _low_states(_sagging(lambda i: 900), headers)
    assert not any(s for _, s in states)
    assert any("no low-voltage warning" in n for n in report.notes)


def test_the_headers_per_key_cell_voltages_are_read_too():
    headers = {k: v for k, v in HEADERS.items() if k != "vbatcellvoltage"}
    headers.update(
        vbat_min_cell_voltage=330, vbat_warning_cell_voltage=350, vbat_max_cell_voltage=430
    )
    _, states = _low_states(_sagging(lambda i: 1200 if i < 1 else 1000), headers)
    assert next(t for t, s in states if s) == pytest.approx(0.1, abs=0.11)
