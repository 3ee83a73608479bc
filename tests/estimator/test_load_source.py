"""The load ladder (issue 18): ESC rpm while it flows, else the measured battery current
drives the packs (what a flight stack does), and every prediction says which; with neither,
no verdict and a note naming what to log."""

from __future__ import annotations

import math

import pytest

from uav_energy.estimator import load_source as rung
from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.forecast import NO_MODEL_CURRENT, scaled
from uav_energy.estimator.mission_cost import Cost
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.samples import BatterySample, HeartbeatSample, RotorSample

T0 = 1_800_000_000 * 10**9
MS = 1_000_000
NAN = math.nan


def _battery(t: int, amps: float, volts: float = 16.0) -> BatterySample:
    return BatterySample(t, 1, 0, volts, amps, NAN, NAN, NAN)


def _current_only(mon: EnergyMonitor, amps, seconds: float, rate_hz: float = 5.0) -> int:
    """Battery reports only (no rotor speeds) at ``rate_hz``; returns the last time."""
    t = T0
    step = int(1000 / rate_hz) * MS
    for k in range(int(seconds * rate_hz) + 1):
        t = T0 + k * step
        mon.update(_battery(t, amps(k * step / 1e9) if callable(amps) else amps))
    return t


def test_a_log_with_only_the_battery_current_predicts_from_it_and_says_so():
    mon = EnergyMonitor(MonitorConfig(pack_count=1))
    y1_start = mon.cells.y1[0]
    _current_only(mon, 12.0, 60.0)
    p = mon.latest
    assert p is not None and p.load_source == rung.CURRENT_ONLY
    assert p.data_status == "ok" and p.energy_status != "unknown"
    # the packs drew the measured current: 12 A for 60 s
    assert mon.consumed_model_as == pytest.approx(12.0 * 60.0, rel=1e-3)
    # remaining time at the measured load: at least the available charge over 12 A, at most
    # all the charge over it (the bound well flows in as the available one drains)
    y1, y2 = p.available_charge_as, p.bound_charge_as
    assert y1 / 12.0 <= p.remaining_flight_time_s < (y1 + y2) / 12.0
    assert mon.cells.y1[0] < y1_start
    # the current is the load, not a model of it: there is no model-vs-measured error
    assert p.current_error_a is None


def test_the_band_of_a_current_only_prediction_is_a_band():
    mon = EnergyMonitor(MonitorConfig(pack_count=1))
    _current_only(mon, lambda t: 10.0 + 4.0 * math.sin(t / 3.0), 60.0)
    p = mon.latest
    band = p.remaining_flight_time_band_s
    assert band is not None and band.low < p.remaining_flight_time_s < band.high


def test_with_neither_rotor_speeds_nor_a_current_there_is_no_verdict_and_it_says_what_to_log():
    mon = EnergyMonitor(MonitorConfig())
    for k in range(100):
        mon.update(HeartbeatSample(T0 + k * 100 * MS, 1, 1, 2, 3, 4))
        mon.update(BatterySample(T0 + k * 100 * MS, 1, 0, 16.0, NAN, NAN, NAN, NAN))
    p = mon.latest
    assert p.load_source == rung.NONE and p.energy_status == "unknown"
    assert p.remaining_flight_time_s is None
    assert "rotors: no data" in p.stale
    assert "ESC rpm" in NO_MODEL_CURRENT and "battery current" in NO_MODEL_CURRENT
    assert "motor outputs" in rung.WHY[rung.NONE]


def _rotors(mon: EnergyMonitor, t: int, v: float = 950.0) -> None:
    mon.update(RotorSample(t, 1, 0, (v,) * 4, source="ESC_STATUS"))


def test_esc_rpm_is_preferred_to_the_measured_current_while_it_flows():
    # (adapt off: the current model would otherwise learn the 250 A, which is its job)
    mon = EnergyMonitor(MonitorConfig(pack_count=1, adapt=False))
    for k in range(500):  # 10 s at 50 Hz, a battery report (of 250 A: not the load) at 5 Hz
        t = T0 + k * 20 * MS
        _rotors(mon, t)
        if k % 10 == 0:
            mon.update(_battery(t + MS, 250.0))
    assert mon.latest.load_source == rung.ESC_RPM
    assert mon.discharge_a < 120.0  # the model current (~96 A), not the 250 A reported


def test_a_rotor_dropout_falls_back_to_the_measured_current_and_back_again():
    mon = EnergyMonitor(MonitorConfig(pack_count=1))
    t = T0
    for k in range(250):
        t = T0 + k * 20 * MS
        _rotors(mon, t)
    rotor_a = mon.discharge_a
    # 10 s with battery reports of 2x the model current, no rotor speeds
    gap = [t + (k + 1) * 200 * MS for k in range(50)]
    for tb in gap:
        mon.update(_battery(tb, 2.0 * rotor_a))
    assert mon.latest.load_source == rung.CURRENT_ONLY
    assert mon.discharge_a == pytest.approx(2.0 * rotor_a)
    _rotors(mon, gap[-1] + 100 * MS)
    assert mon.load_source == rung.ESC_RPM
    assert mon.discharge_a == pytest.approx(rotor_a, rel=1e-6)


def test_rotor_source_current_ignores_the_rotor_speeds():
    mon = EnergyMonitor(MonitorConfig(pack_count=1, rotor_source="current"))
    for k in range(500):
        t = T0 + k * 20 * MS
        _rotors(mon, t)
        if k % 10 == 0:
            mon.update(_battery(t + MS, 7.0))
    assert mon.latest.load_source == rung.CURRENT_ONLY
    assert mon.consumed_model_as == pytest.approx(7.0 * 9.98, rel=2e-2)


def test_a_bad_rotor_source_is_refused():
    from uav_energy.errors import ParameterError

    with pytest.raises(ParameterError, match="rotor_source"):
        MonitorConfig(rotor_source="guess")


def test_current_only_scales_the_models_costs_to_the_measured_load():
    mon = EnergyMonitor(MonitorConfig(pack_count=1))
    assert mon.current_scale() == 1.0  # nothing measured yet
    _current_only(mon, 30.0, 200.0)
    k = mon.current_scale()
    from uav_energy.model.load import hover_battery_current_a

    i_h = hover_battery_current_a(mon.vehicle, mon.hover_speed_rad_s(), "paper", 0.0)
    assert k == pytest.approx(mon.load.value / i_h, rel=1e-9)
    assert k * i_h == pytest.approx(30.0, rel=0.02)  # the load, averaged over 50 s
    cost = Cost(100.0, 5000.0, 1000.0, ((10.0, 60.0), (8.0, 40.0)), 9.0)
    c2 = scaled(cost, 2.0)
    assert c2.time_s == 100.0 and c2.charge_as == 2000.0 and c2.energy_j == 10000.0
    assert c2.segments == ((20.0, 60.0), (16.0, 40.0)) and c2.end_hover_current_a == 18.0
    assert scaled(cost, 1.0) is cost


def test_a_gap_in_the_reports_is_charged_what_the_counter_rose_by():
    # 10 A for 10 s, then 20 s without a report (the vehicle idled at 2 A: the counter says
    # so), then 10 A again. The averaged load (10 A) held over the gap would draw 200 A s.
    mon = EnergyMonitor(MonitorConfig(pack_count=1))
    q = 0.0
    t = T0
    for k in range(51):
        t = T0 + k * 200 * MS
        mon.update(BatterySample(t, 1, 0, 16.0, 10.0, q, NAN, NAN))
        q += 10.0 * 0.2
    q -= 10.0 * 0.2
    before = mon.consumed_model_as
    for k in range(1, 100):  # position-free idle ticks through the gap change nothing
        mon.tick(t + k * 200 * MS)
    gap_end = t + 20_000 * MS
    q_end = q + 10.0 * 0.2 + 2.0 * 19.8  # the first 0.2 s at 10 A, then 2 A
    mon.update(BatterySample(gap_end, 1, 0, 16.0, 10.0, q_end, NAN, NAN))
    assert mon.consumed_model_as - before == pytest.approx(q_end - q, rel=1e-6)
    assert mon.consumed_model_as == pytest.approx(q_end, rel=1e-6)


def _imu(t: int, fz: float = -9.80665):
    from uav_energy.samples import ImuSample

    return ImuSample(t, 1, (0.0, 0.0, fz))


def _heartbeat(t: int, armed: bool):
    return HeartbeatSample(t, 1, 1, 2, 12, 4 if armed else 3)


def test_the_thrust_rung_holds_the_weight_on_four_rotors_while_armed():
    from uav_energy.model.hover import rotor_speed_for_thrust_rad_s

    mon = EnergyMonitor(MonitorConfig(pack_count=1, adapt=False))
    af = mon.vehicle.airframe
    mon.update(_heartbeat(T0, armed=False))
    for k in range(25):  # on the ground, disarmed: the accelerometer reads g, no thrust
        mon.update(_imu(T0 + k * 40 * MS))
    assert mon.load_source == rung.THRUST and mon.speeds == [0.0] * 4
    mon.update(_heartbeat(T0 + 10**9, armed=True))
    for k in range(100):  # hover, then 1.2 g (climbing)
        mon.update(_imu(T0 + 10**9 + k * 40 * MS, -9.80665 if k < 50 else -1.2 * 9.80665))
        if k == 49:
            v_h = rotor_speed_for_thrust_rad_s(af, af.mass_kg * 9.80665)
            assert mon.speeds == pytest.approx([v_h] * 4, rel=1e-3)
            assert v_h == pytest.approx(float(mon.hover_speed_rad_s()), rel=1e-6)
    v = rotor_speed_for_thrust_rad_s(af, 1.2 * af.mass_kg * 9.80665)
    assert mon.speeds == pytest.approx([v] * 4, rel=1e-3)
    assert mon.latest.load_source == rung.THRUST


def test_motor_commands_are_preferred_to_the_thrust():
    from uav_energy.samples import MotorCommandSample

    mon = EnergyMonitor(MonitorConfig(pack_count=1, adapt=False))
    mon.update(_heartbeat(T0, armed=True))
    for k in range(50):
        t = T0 + k * 20 * MS
        mon.update(MotorCommandSample(t, 1, 0, (1500.0,) * 4))
        mon.update(_imu(t + MS))
    assert mon.load_source == rung.COMMANDS
    mon2 = EnergyMonitor(MonitorConfig(pack_count=1, adapt=False, rotor_source="thrust"))
    mon2.update(_heartbeat(T0, armed=True))
    for k in range(50):
        t = T0 + k * 20 * MS
        mon2.update(MotorCommandSample(t, 1, 0, (1500.0,) * 4))
        mon2.update(_imu(t + MS))
    assert mon2.load_source == rung.THRUST
