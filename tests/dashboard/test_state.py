"""The hand-over record and the colour thresholds: pure functions, no terminal."""

from __future__ import annotations

import pytest

from uav_energy.dashboard.config import DashboardConfig
from uav_energy.dashboard.levels import (
    CRITICAL,
    OK,
    WARNING,
    clock,
    mission_level,
    overall_level,
    remaining_level,
)
from uav_energy.dashboard.state import StateBuffer
from uav_energy.errors import ParameterError
from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.sources.replay import ReplaySource

from .fixtures import OK_PREDICTION, SURVEY_LOG, WARNING_PREDICTION, ok_snapshot, stale_snapshot


def _fill(buffer: StateBuffer, seconds: float) -> EnergyMonitor:
    mon = EnergyMonitor(MonitorConfig())
    src = ReplaySource(SURVEY_LOG, end_s=seconds)
    for item in src:
        for s in item.samples:
            e = mon.update(s)
            if e is not None:
                buffer.write(e)
    src.close()
    return mon


def test_buffer_history_is_bounded_and_snapshots_copy_the_monitors_latest_state():
    buf = StateBuffer(history_length=50)
    mon = _fill(buf, 20.0)
    snap = buf.snapshot()
    assert len(snap.history.power_w) == 50 and len(snap.history.state_of_charge) == 50
    assert snap.prediction is mon.latest
    assert snap.motors is not None and snap.motors.speeds_rad_s == mon.motor_state().speeds_rad_s
    assert snap.wells is not None and len(snap.wells.available_charge_as) == len(mon.bank.packs)
    assert set(snap.last_seen_ns) == set(mon.last_seen_ns)
    assert all(snap.last_seen_ns[k] <= mon.last_seen_ns[k] for k in mon.last_seen_ns)
    assert snap.system_id == 1 and snap.autopilot == 3


def test_buffer_keeps_the_last_model_fit_across_estimates_without_one():
    buf = StateBuffer()
    assert buf.snapshot().model_fit is None
    mon = EnergyMonitor(MonitorConfig())
    src = ReplaySource(SURVEY_LOG, end_s=20.0)
    fits: list[object] = []
    without = 0
    for item in src:
        for s in item.samples:
            e = mon.update(s)
            if e is None:
                continue
            buf.write(e)
            if e.model is not None:
                fits.append(e.model)
            else:
                without += 1
            # the newest one sent, whichever estimate came last
            assert buf.snapshot().model_fit is (fits[-1] if fits else None)
    src.close()
    # sparse (at most once a second, and only when it changed): most estimates carry none
    assert len(fits) >= 2 and without > 5 * len(fits)
    fit = buf.snapshot().model_fit
    assert fit is not None and fit.current is not None and fit.current.updates > 0
    buf.reset()  # a replay starting over forgets what the previous run learnt
    assert buf.snapshot().model_fit is None


def test_snapshot_is_the_same_object_until_the_state_changes():
    buf = StateBuffer()
    first = buf.snapshot()
    assert buf.snapshot() is first
    buf.set_now(123)
    second = buf.snapshot()
    assert second is not first and second.now_ns == 123
    assert buf.snapshot() is second


def test_staleness_comes_from_the_prediction_and_from_sample_age():
    assert not ok_snapshot().any_stale
    stale = stale_snapshot()
    assert stale.is_stale("rotors") and stale.is_stale("battery")
    assert stale.age_s("rotors") == pytest.approx(6.02)


def test_levels_follow_the_dashboard_thresholds():
    cfg = DashboardConfig()
    assert remaining_level(OK_PREDICTION, cfg) == OK
    assert remaining_level(WARNING_PREDICTION, cfg) == WARNING
    from dataclasses import replace

    assert remaining_level(replace(OK_PREDICTION, remaining_flight_time_s=59.0), cfg) == CRITICAL
    assert remaining_level(replace(OK_PREDICTION, return_now=True), cfg) == CRITICAL
    assert mission_level(WARNING_PREDICTION, cfg) == WARNING
    assert mission_level(replace(OK_PREDICTION, mission_feasible=False), cfg) == CRITICAL
    assert overall_level(OK_PREDICTION, cfg) == OK
    assert overall_level(OK_PREDICTION, DashboardConfig(warning_remaining_s=400.0)) == WARNING


def test_speed_steps_clamp_at_both_ends_and_bad_configs_are_refused():
    cfg = DashboardConfig()
    assert cfg.faster(1.0) == 2.0 and cfg.faster(100.0) == 100.0
    assert cfg.slower(1.0) == 0.5 and cfg.slower(0.25) == 0.25
    assert cfg.faster(3.0) == 5.0 and cfg.slower(3.0) == 2.0
    with pytest.raises(ParameterError):
        DashboardConfig(refresh_hz=0.0)
    with pytest.raises(ParameterError):
        DashboardConfig(critical_remaining_s=200.0)


def test_clock_writes_durations_as_minutes_and_seconds():
    assert clock(398.0) == "6:38"
    assert clock(-128.0) == "-2:08"
    assert clock(3725.0) == "1:02:05"
    assert clock(None) == "--:--"
