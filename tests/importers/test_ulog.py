"""The real PX4 v1.9 ULog (UAVCAN quad, per-motor rpm) imported: what the log README says is
in it comes out as MAVLink, at plausible Unix times."""

from __future__ import annotations

import struct
from collections import defaultdict
from datetime import UTC, datetime
from pathlib import Path

import jsonschema
import pytest

from tests.importers import ULOG_NAME, Imported, read_back, real_log
from uav_energy.importers import REPORT_TOPIC, ImportReport, import_log, report_json_schema
from uav_energy.importers.ulog_file import NO_ESC_STATUS
from uav_energy.mavlink.dialect import mavlink
from uav_energy.mavlink.json_codec import message_to_dict


@pytest.fixture(scope="module")
def imported(tmp_path_factory) -> tuple[ImportReport, Imported, list[float]]:
    steps: list[float] = []
    out = tmp_path_factory.mktemp("ulog") / "px4.mcap"
    report = import_log(real_log(ULOG_NAME), out, progress=steps.append)
    return report, read_back(out), steps


def test_esc_status_carries_four_rpm_values_in_the_logged_range(imported):
    _, log, _ = imported
    escs = log.messages("ESC_STATUS")
    assert len(escs) == 127  # esc_status ~3.2 Hz over the log
    rpms = [r for m in escs for r in m["rpm"]]
    assert all(m["index"] == 0 and len(m["rpm"]) == 4 for m in escs)
    assert 1330 <= min(rpms) <= 1340 and 2970 <= max(rpms) <= 2980
    volts = [v for m in escs for v in m["voltage"]]
    assert min(volts) > 21.7 and max(volts) < 22.9  # the ESCs see the 6S pack


def test_battery_status_voltage_and_current_match_the_log(imported):
    _, log, _ = imported
    bats = log.messages("BATTERY_STATUS")
    volts = [m["voltages"][0] / 1000 for m in bats]
    amps = [m["current_battery"] / 100 for m in bats]
    assert min(volts) == pytest.approx(21.75, abs=0.01) and max(volts) == pytest.approx(
        22.58, abs=0.01
    )
    assert min(amps) == pytest.approx(26.6, abs=0.05) and max(amps) == pytest.approx(73.9, abs=0.05)
    assert all(m["voltages"][1:] == [65535] * 9 for m in bats)  # pack voltage in cell 0
    assert len(log.messages("SYS_STATUS")) == len(bats)


def test_consumed_charge_over_the_log_is_615_8_mah(imported):
    _, log, _ = imported
    consumed = [m["current_consumed"] for m in log.messages("BATTERY_STATUS")]
    assert consumed[-1] - consumed[0] == pytest.approx(615.8, rel=0.02)


def test_log_spans_about_44_s_and_the_converted_topics_39_6_s(imported):
    report, log, _ = imported
    assert report.source_duration_s == pytest.approx(44.0, abs=0.1)
    assert report.duration_s == pytest.approx(39.6, abs=0.1)
    t = log.times_ns("ESC_STATUS")
    assert (len(t) - 1) / ((t[-1] - t[0]) / 1e9) == pytest.approx(3.2, abs=0.1)


def test_unix_time_comes_from_gps_and_is_in_may_2019(imported):
    report, _, _ = imported
    start = datetime.fromtimestamp(report.start_unix_ns / 1e9, UTC)
    assert start.year in (2018, 2019, 2020)
    assert start.isoformat(timespec="seconds") == "2019-05-13T14:09:19+00:00"
    assert report.time_base.startswith("GPS UTC")
    assert not any("boot" in w for w in report.warnings)


def test_local_position_and_wind_are_present(imported):
    _, log, _ = imported
    assert len(log.messages("LOCAL_POSITION_NED")) == 315
    winds = [(m["wind_x"] ** 2 + m["wind_y"] ** 2) ** 0.5 for m in log.messages("WIND_COV")]
    assert 1.5 < max(winds) <= 2.0  # README: up to 2 m/s


def test_heartbeat_is_a_px4_quadrotor_in_mission_then_rtl(imported):
    _, log, _ = imported
    beats = log.messages("HEARTBEAT")
    assert {(m["type"], m["autopilot"]) for m in beats} == {(2, 12)}
    modes = [(m["custom_mode"] >> 16 & 0xFF, m["custom_mode"] >> 24) for m in beats]
    assert modes[0] == (4, 4) and modes[-1] == (4, 5)  # AUTO.MISSION, then AUTO.RTL
    assert sorted(set(modes)) == [(4, 4), (4, 5)]


def test_mission_is_reconstructed_from_the_seven_setpoints_and_reported(imported):
    report, log, _ = imported
    items = log.messages("MISSION_ITEM_INT")
    assert [m["seq"] for m in items] == list(range(8))
    assert [m["command"] for m in items] == [16] * 7 + [21]  # home, 6 waypoints, land
    assert {m["frame"] for m in items} == {5}  # GLOBAL_INT: PX4 setpoints are AMSL
    assert any("reconstructed from setpoints" in n for n in report.notes)
    assert any("no home_position" in w for w in report.warnings)
    assert len(log.messages("HOME_POSITION")) == 1


def test_every_frame_is_mavlink2_from_system_1_component_1_with_rising_sequence(imported):
    _, log, _ = imported
    assert {f[0] for _, f in log.frames} == {0xFD}
    assert {(f[5], f[6]) for _, f in log.frames} == {(1, 1)}
    seqs = [f[4] for _, f in log.frames]
    assert len(set(seqs)) == 256


def test_decoded_json_topics_equal_the_raw_frames_decoded_again(imported):
    _, log, _ = imported
    parser = mavlink.MAVLink(None)
    again: dict[str, list[tuple[int, dict]]] = defaultdict(list)
    for t_ns, frame in log.frames:
        msg = parser.decode(bytearray(frame))
        again[f"/mavlink/{msg.get_type()}"].append((t_ns, message_to_dict(msg)))
    assert dict(again) == {k: v for k, v in log.json.items() if k.startswith("/mavlink/")}


def test_report_is_in_the_log_and_the_metadata_names_the_source(imported):
    report, log, _ = imported
    ((_, stored),) = log.json[REPORT_TOPIC]
    assert stored == report.to_json()
    jsonschema.validate(stored, report_json_schema())
    assert log.metadata["import_source_file"] == ULOG_NAME
    assert log.metadata["import_format"] == "ulog"
    assert log.metadata["source"] == f"import:ulog:{ULOG_NAME}"
    assert not any(s.source.startswith("actuator_outputs") for s in report.skipped)


def test_progress_rises_from_0_to_1(imported):
    _, _, steps = imported
    assert steps == sorted(steps) and steps[-1] == 1.0 and len(steps) > 10


def _outputs(m: dict) -> list[int]:
    return [m[f"servo{k}_raw"] for k in range(1, 17)]


def test_each_actuator_outputs_instance_is_a_servo_output_raw_port(imported):
    report, log, _ = imported
    servos = log.messages("SERVO_OUTPUT_RAW")
    by_port = defaultdict(list)
    for m in servos:
        by_port[m["port"]].append(_outputs(m))
    assert {p: len(v) for p, v in by_port.items()} == {0: 361, 1: 364, 2: 366}  # ~9.6 Hz each
    # port 0, the main PWM outputs (8): all 0, unused with UAVCAN ESCs
    assert {v for out in by_port[0] for v in out} == {0}
    # port 1, the UAVCAN ESCs: raw commands 0..8191, not us; 0 once disarmed (last sample)
    motors = [v for out in by_port[1][:-1] for v in out[:4]]
    assert min(motors) == 2457 and max(motors) == 6158  # 2457 = 30 % of 8191: armed idle
    assert sorted(motors)[len(motors) // 2] == pytest.approx(4493, abs=5)  # flying: ~55 %
    assert by_port[1][-1][:4] == [0, 0, 0, 0] and {out[4] for out in by_port[1]} <= {0, 4096}
    assert any("actuator_outputs[1]" in n and "UAVCAN ESC raw commands" in n for n in report.notes)
    # port 2, the aux outputs: PWM us; 6 outputs, the rest unused
    assert {tuple(out[6:]) for out in by_port[2]} == {(0,) * 10}
    assert (
        1000
        <= min(v for out in by_port[2] for v in out[:6])
        <= max(v for out in by_port[2] for v in out[:6])
        <= 1500
    )


def test_the_parameters_go_out_before_the_first_motor_command(imported):
    report, log, _ = imported
    parser = mavlink.MAVLink(None)
    kinds = [parser.decode(bytearray(f)).get_type() for _, f in log.frames]
    first_servo = kinds.index("SERVO_OUTPUT_RAW")
    assert kinds.count("PARAM_VALUE") == 759
    assert max(k for k, kind in enumerate(kinds) if kind == "PARAM_VALUE") < first_servo
    names = {m["param_id"] for m in log.messages("PARAM_VALUE")}
    assert {"UAVCAN_ENABLE", "MOT_ORDERING", "PWM_AUX_MIN", "PWM_AUX_MAX", "BAT_N_CELLS"} <= names
    assert not any(w.startswith("no esc_status") for w in report.warnings)


def _without_topic(src: Path, topic: str) -> bytes:
    """The ULog ``src`` with the data messages of ``topic`` left out (its definition kept)."""
    data = src.read_bytes()
    out, pos, ids = bytearray(data[:16]), 16, set()
    while pos + 3 <= len(data):
        size, kind = struct.unpack_from("<HB", data, pos)
        body = data[pos + 3 : pos + 3 + size]
        if kind == ord("A") and body[3:].decode("ascii", "replace") == topic:
            ids.add(struct.unpack_from("<H", body, 1)[0])
        if not (kind == ord("D") and struct.unpack_from("<H", body)[0] in ids):
            out += data[pos : pos + 3 + size]
        pos += 3 + size
    return bytes(out)


def test_a_ulog_without_esc_status_says_rotor_speed_comes_from_the_commands(tmp_path):
    (tmp_path / "no_esc.ulg").write_bytes(_without_topic(real_log(ULOG_NAME), "esc_status"))
    report = import_log(tmp_path / "no_esc.ulg", tmp_path / "out.mcap")
    assert NO_ESC_STATUS in report.warnings
    assert "ESC_STATUS" not in report.written and report.written["SERVO_OUTPUT_RAW"] == 1091
    assert any(s.source == "esc_status" and s.reason == "not in this log" for s in report.skipped)
