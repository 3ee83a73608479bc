"""Truth from the log itself (issue 18): where the vehicle reports its own low battery
(BATTERY_STATUS charge_state, as PX4's battery_status.warning imports), the monitor's
predicted time of the reserve (the vehicle's own threshold, BAT_LOW_THR) is judged against
it at 20/50/80% of the time before the report."""

from __future__ import annotations

import json
import struct
from pathlib import Path

import pytest

from tests.cli_guard import run_cli
from uav_energy.mavlink import encode
from uav_energy.mavlink.dialect import mavlink

T0_US = 1_700_000_000_000_000
CAPACITY_MAH = 1000.0
AMPS = 10.0
LOW_THR = 0.15


def _tlog(path: Path, *, report_low: bool) -> float:
    """A current-only vehicle at 10 A on a 1000 mAh pack that says BAT_LOW_THR = 0.15 and
    reports charge_state LOW once its counter passes 85%: returns that time (s)."""
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    data = bytearray()
    low_at = None

    def put(t_s: float, msg) -> None:
        data.extend(struct.pack(">Q", T0_US + int(t_s * 1e6)) + bytes(msg.pack(mav)))
        mav.seq = (mav.seq + 1) % 256

    put(0.0, encode.param_value("BATT_CAPACITY", CAPACITY_MAH, 0, 2))
    put(0.0, encode.param_value("BAT_LOW_THR", LOW_THR, 1, 2))
    for k in range(0, 2 * 330):
        t = k / 2.0
        used_mah = AMPS * t / 3.6
        remaining = 1.0 - used_mah / CAPACITY_MAH
        low = report_low and remaining <= LOW_THR
        if low and low_at is None:
            low_at = t
        if k % 2 == 0:
            put(t, mavlink.MAVLink_heartbeat_message(2, 12, 0, 0, 4, 3))
        put(
            t,
            encode.battery_status(
                battery_id=0,
                pack_voltage_v=15.0,
                current_a=AMPS,
                consumed_mah=used_mah,
                consumed_energy_j=None,
                remaining_pct=100.0 * remaining,
                charge_state=(
                    mavlink.MAV_BATTERY_CHARGE_STATE_LOW
                    if low
                    else mavlink.MAV_BATTERY_CHARGE_STATE_OK
                ),
            ),
        )
    path.write_bytes(bytes(data))
    return low_at if low_at is not None else float("nan")


def test_the_vehicles_low_battery_report_judges_the_predicted_reserve(tmp_path):
    log = tmp_path / "low.tlog"
    low_at = _tlog(log, report_low=True)
    assert low_at == pytest.approx(306.0, abs=0.6)
    r = run_cli(["replay", log, "--headless", "--json"])
    assert r.code == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["load_source"] == "current only"
    assert s["vehicle_low_s"] == pytest.approx(low_at, abs=0.6)
    assert s["reserve"]["origin"].startswith("BAT_LOW_THR = 0.15")
    judged = s["reserve_predicted"]
    assert set(judged) == {"20%", "50%", "80%"}
    for k, v in judged.items():
        # a constant current on a pack the vehicle states: the reserve predicted within 2%
        assert v["predicted_s"] is not None, k
        assert abs(v["error_pct"]) < 2.0, (k, v)
    kinds = [a["kind"] for a in s["alerts"]]
    assert "vehicle_low" in kinds
    text = run_cli(["replay", log, "--headless"]).stdout
    assert "vehicle reported its battery low" in text and "predicted reserve at 50% of it" in text


def test_a_log_without_a_low_battery_report_reports_none(tmp_path):
    log = tmp_path / "ok.tlog"
    _tlog(log, report_low=False)
    s = json.loads(run_cli(["replay", log, "--headless", "--json"]).stdout)
    assert s["vehicle_low_s"] is None and s["reserve_predicted"] == {}


def test_a_dataflash_logs_batt_low_volt_held_is_the_vehicles_low_report_in_replay(tmp_path):
    # a generated ArduCopter log (no ERR record): BAT falling 0.1 V/s below BATT_LOW_VOLT
    # 14.0 V from 5 s, held for ArduPilot's default 10 s BATT_LOW_TIMER: low at 15 s
    from tests.importers.dataflash_synth import sagging_battery_log

    log = tmp_path / "sag.bin"
    sagging_battery_log(log, lambda t: 14.5 - 0.1 * t)
    r = run_cli(["replay", log, "--headless", "--json"])
    assert r.code == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["vehicle_low_s"] == pytest.approx(15.0, abs=0.2)
    assert "vehicle_low" in [a["kind"] for a in s["alerts"]]
