"""The real Betaflight 4.5.1 blackbox log (two flights in one file) imported: the flight the
log README describes comes out as MAVLink with its rotor speeds, battery and motor commands,
and a flight the file does not hold, or a missing orangebox, is one line."""

from __future__ import annotations

import hashlib
import statistics
import sys

import jsonschema
import pytest

from tests.importers import BETAFLIGHT_NAME, Imported, read_back, real_log
from uav_energy.errors import InputError
from uav_energy.importers import (
    REPORT_TOPIC,
    ImportReport,
    detect_format,
    import_log,
    report_json_schema,
)
from uav_energy.importers.blackbox_flight import NO_ROTOR_SPEED
from uav_energy.mavlink.dialect import mavlink


@pytest.fixture(scope="module")
def flight2(tmp_path_factory) -> tuple[ImportReport, Imported]:
    out = tmp_path_factory.mktemp("bbl") / "flight2.mcap"
    report = import_log(real_log(BETAFLIGHT_NAME), out)
    return report, read_back(out)


def test_the_default_flight_is_the_longest_the_24_6_s_flight_2(flight2):
    report, log = flight2
    assert report.format == "betaflight" and report.duration_s == pytest.approx(24.6, abs=0.3)
    assert log.metadata["import_format"] == "betaflight"
    assert any(n.startswith("flight 2 of the 2 in the file (the longest)") for n in report.notes)
    assert any("1: 3.5 s, 2: 24.6 s" in n for n in report.notes)
    assert report.read["main frames (I, P)"] == 25031  # log README: 25,031 frames


def test_the_report_in_the_log_is_the_one_returned_and_fits_its_schema(flight2):
    report, log = flight2
    ((_, written),) = log.json[REPORT_TOPIC]
    jsonschema.validate(written, report_json_schema())
    assert written == report.to_json() and written["format"] == "betaflight"


def test_esc_status_carries_mechanical_rpm_with_the_logged_medians(flight2):
    _, log = flight2
    escs = log.messages("ESC_STATUS")
    assert all(m["index"] == 0 and len(m["rpm"]) == 4 for m in escs)
    for k in range(4):
        median = statistics.median(m["rpm"][k] for m in escs)
        assert 15_500 <= median <= 18_500  # README: mechanical median ~16,500-17,800 rpm
    assert 22_000 < max(r for m in escs for r in m["rpm"]) < 25_000  # README: peak ~24,000


def test_rotor_speed_and_motor_commands_are_decimated_to_50_hz(flight2):
    _, log = flight2
    for name in ("ESC_STATUS", "SERVO_OUTPUT_RAW"):
        t = log.times_ns(name)
        assert (len(t) - 1) / ((t[-1] - t[0]) / 1e9) == pytest.approx(50.0, rel=0.01)
    t = log.times_ns("BATTERY_STATUS")
    assert (len(t) - 1) / ((t[-1] - t[0]) / 1e9) == pytest.approx(10.0, rel=0.02)


def test_battery_current_voltage_and_consumed_charge_match_the_log(flight2):
    _, log = flight2
    bats = log.messages("BATTERY_STATUS")
    amps = [m["current_battery"] / 100 for m in bats]
    volts = [m["voltages"][0] / 1000 for m in bats]
    assert statistics.mean(amps) == pytest.approx(33.5, abs=2.0)
    assert min(volts) >= 10.0 and max(volts) <= 12.5
    assert bats[-1]["current_consumed"] == pytest.approx(229, abs=15)  # README: ~229 mAh
    assert all(m["battery_remaining"] == -1 for m in bats)


def test_the_report_names_the_current_sensor_scale_80(flight2):
    report, log = flight2
    assert any("current-sensor scale (ibata_scale) is 80" in w for w in report.warnings)
    params = {m["param_id"]: m["param_value"] for m in log.messages("PARAM_VALUE")}
    assert params["IBATA_SCALE"] == 80


def test_parameters_give_the_pole_count_and_the_cell_voltages_in_volts(flight2):
    _, log = flight2
    params = {m["param_id"]: m["param_value"] for m in log.messages("PARAM_VALUE")}
    assert params["MOT_POLE_COUNT"] == 14
    assert params["VBAT_MIN_CELL_V"] == pytest.approx(3.30, abs=1e-6)
    assert params["VBAT_WARN_CELL_V"] == pytest.approx(3.50, abs=1e-6)
    assert params["VBAT_MAX_CELL_V"] == pytest.approx(4.30, abs=1e-6)
    assert params["VBAT_CELL_COUNT"] == 3  # a 3S pack


def test_servo_outputs_are_the_motor_commands_in_1000_to_2000_us(flight2):
    _, log = flight2
    outs = log.messages("SERVO_OUTPUT_RAW")
    pwm = [m[f"servo{k}_raw"] for m in outs for k in range(1, 5)]
    assert min(pwm) >= 1000 and max(pwm) <= 2000
    # hover-like: the commands' median sits mid-range (motor[] median 1299-1426 of 158..2047)
    assert 1500 < statistics.median(pwm) < 1700
    assert all(m["servo5_raw"] == 0 for m in outs)  # a quad: outputs 5-16 unused


def test_heartbeat_is_a_generic_autopilot_quadrotor_at_1_hz(flight2):
    report, log = flight2
    beats = log.messages("HEARTBEAT")
    assert len(beats) == 25  # 24.6 s
    assert {(m["type"], m["autopilot"]) for m in beats} == {
        (mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_GENERIC)
    }
    assert report.time_base.startswith("fallback")  # the header's date is year 0: no clock
    assert "GLOBAL_POSITION_INT" not in report.written  # no GPS in this log


def test_flight_1_is_the_3_5_s_ground_spin_up(tmp_path):
    report = import_log(real_log(BETAFLIGHT_NAME), tmp_path / "f1.mcap", flight=1)
    assert report.duration_s == pytest.approx(3.5, abs=0.1)
    assert any("chosen with --flight" in n for n in report.notes)


def test_a_flight_the_file_does_not_hold_is_one_line_naming_the_flights(tmp_path):
    with pytest.raises(InputError) as err:
        import_log(real_log(BETAFLIGHT_NAME), tmp_path / "f3.mcap", flight=3)
    text = str(err.value)
    assert "there is no flight 3: the file holds 2 flights (1: 3.5 s, 2: 24.6 s)" in text
    assert "\n" not in text and err.value.hint == "give --flight 1 to 2"
    assert not (tmp_path / "f3.mcap").exists()


def test_a_txt_file_with_the_blackbox_header_is_a_blackbox_log(tmp_path):
    data = real_log(BETAFLIGHT_NAME).read_bytes()
    (tmp_path / "LOG00004.TXT").write_bytes(data[:60_000])
    assert detect_format(tmp_path / "LOG00004.TXT") == ("betaflight", "magic bytes")


def test_the_source_is_never_written(tmp_path):
    src = real_log(BETAFLIGHT_NAME)
    before = hashlib.sha256(src.read_bytes()).hexdigest()
    import_log(src, tmp_path / "out.mcap", flight=1)
    assert hashlib.sha256(src.read_bytes()).hexdigest() == before
    (tmp_path / "copy.bbl").write_bytes(src.read_bytes()[:60_000])
    with pytest.raises(InputError, match="writing it would destroy the input"):
        import_log(tmp_path / "copy.bbl", tmp_path / "copy.bbl")


def test_without_orangebox_the_import_names_the_extra(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "orangebox", None)  # `import orangebox` fails
    with pytest.raises(InputError) as err:
        import_log(real_log(BETAFLIGHT_NAME), tmp_path / "out.mcap")
    assert "needs the optional orangebox package" in str(err.value)
    assert err.value.hint == "pip install 'uav-energy[betaflight]'"
    assert err.value.exit_code == 2 and not (tmp_path / "out.mcap").exists()


def test_a_log_without_erpm_fields_reports_no_rotor_speed_and_keeps_battery_and_commands(
    tmp_path,
):
    # a log of a vehicle without bidirectional DShot: the same frames, eRPM named otherwise
    data = real_log(BETAFLIGHT_NAME).read_bytes().replace(b"eRPM[", b"debug[")
    (tmp_path / "no_erpm.bbl").write_bytes(data)
    report = import_log(tmp_path / "no_erpm.bbl", tmp_path / "out.mcap")
    assert NO_ROTOR_SPEED in report.warnings and NO_ROTOR_SPEED.startswith(
        "no eRPM: rotor speed unavailable"
    )
    assert "ESC_STATUS" not in report.written
    assert report.written["BATTERY_STATUS"] == 247 and report.written["SERVO_OUTPUT_RAW"] == 1231
    assert any(s.source == "debug[..]" for s in report.skipped)


def test_the_real_logs_low_voltage_warning_is_never_reached(flight2):
    # 3 cells x 3.50 V = 10.50 V; the 100 ms means stay above it (lowest 11.13 V)
    report, log = flight2
    assert all(m["charge_state"] == 0 for m in log.messages("BATTERY_STATUS"))
    note = next(n for n in report.notes if n.startswith("low-voltage warning"))
    assert "3 cells x 3.50 V = 10.50 V: never reached" in note and "11.13 V" in note
