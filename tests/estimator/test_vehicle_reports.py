"""The monitor starts from what the vehicle reports of itself, on real logs: its own charge
(remaining %), its own capacity parameter, and a PX4 log's voltage-based remaining %."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.cli_guard import main

LOGS = Path(__file__).resolve().parents[3] / "shared" / "logs"
PX4_LOG = LOGS / "px4_v1.9_uavcan_quad_esc_rpm_auterion.ulg"
DATAFLASH_LOG = LOGS / "ardupilot_copter3.6.7_quad_mission_battery_discuss39722.bin"


def _replay_json(log: Path, capsys, *extra: str) -> dict:
    if not log.exists():
        pytest.skip(f"{log} is not here")
    rc = main(["replay", str(log), "--headless", "--json", *extra])
    assert rc in (0, 1)
    return json.loads(capsys.readouterr().out)


def test_the_dataflash_logs_capacity_parameter_is_the_packs_drawable_charge(capsys):
    s = _replay_json(DATAFLASH_LOG, capsys)
    pack = s["model_fit"]["pack"]
    assert "BATT_CAPACITY = 20000 mAh" in pack["prior_source"]
    assert pack["prior_drawable_as"] == pytest.approx(72000.0)
    assert pack["drawable_as"] == pytest.approx(72000.0, rel=0.25)


def test_the_px4_log_starts_from_its_own_charge_not_from_a_full_preset_pack(capsys):
    from uav_energy.estimator.config import MonitorConfig
    from uav_energy.pipeline import replay_log
    from uav_energy.sinks.base import Callback

    s = _replay_json(PX4_LOG, capsys)
    fills = []

    def keep(e):
        drawable = e.model.pack.drawable_as if e.model and e.model.pack else None
        if drawable:
            fills.append(e.wells.available_charge_as[0] / drawable)

    replay_log(PX4_LOG, MonitorConfig(), sinks=[Callback(keep)])
    # the log reports 41% -> 36%: the flying pack starts there, not full
    assert fills and 0.3 < fills[0] < 0.45 and 0.3 < fills[-1] < 0.45
    fit = s["model_fit"]
    assert fit["pack"]["packs_seen"] == [0]
    assert fit["pack"]["prior_source"] == "profile"  # BAT_CAPACITY is -1 (unset)
    # voltage-based remaining %: the filter must know it is noisy, not be sure of itself
    assert fit["pack"]["drawable_sigma_as"] > 0.05 * fit["pack"]["drawable_as"]
    assert fit["current"]["updates"] > 20
    assert abs(s["consumed_error_as"]) < 0.05 * s["consumed_measured_as"]


def test_with_adapt_off_the_profile_is_trusted_and_said_so(capsys):
    s = _replay_json(PX4_LOG, capsys, "--adapt", "off")
    assert s["model_fit"] is None


def test_a_vehicle_that_reports_one_battery_flies_on_one_pack(capsys):
    s = _replay_json(PX4_LOG, capsys)
    assert "1 pack: the vehicle reports one battery" in s["model_fit"]["note"]
    told = _replay_json(PX4_LOG, capsys, "--packs", "2")
    assert "1 pack" not in told["model_fit"]["note"]  # the user said so: kept
    root = Path(__file__).resolve().parents[2]
    two = _replay_json(root / "replay_logs" / "survey_drain.mcap", capsys, "--end", "60")
    assert "1 pack" not in two["model_fit"]["note"]  # it reports packs 0 and 1


def test_a_battery_heard_late_brings_the_profiles_pack_back():
    from uav_energy.estimator.config import MonitorConfig
    from uav_energy.estimator.monitor import EnergyMonitor
    from uav_energy.samples import BatterySample, RotorSample

    ns = 1_000_000_000
    mon = EnergyMonitor(MonitorConfig())
    for k in range(200):  # 20 s of one battery
        t = k * ns // 10
        mon.update(RotorSample(t, 1, 0, (900.0,) * 4, (float("nan"),) * 4))
        mon.update(BatterySample(t, 1, 0, 12.0, 100.0, 100.0 * k / 10, float("nan"), 0.9))
    assert len(mon.cells.y1) == 1
    t = 200 * ns // 10
    mon.update(BatterySample(t, 1, 1, 12.0, 0.0, 0.0, float("nan"), 1.0))
    assert len(mon.cells.y1) == 2
    assert "1 pack" not in mon.model_fit().note
