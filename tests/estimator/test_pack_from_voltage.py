"""The pack from its voltage: a vehicle whose battery reports carry a voltage only (no
remaining %, no consumed charge) is placed through the profile's open-circuit voltage
curve, and without a curve the monitor says why it starts full.

The flight: the simulator flies the survey on one pack started at 60%, with a curved OCV
(a LiPo-like knee) and an internal resistance, its BATTERY_STATUS stripped to the voltage
and current (remaining -1, consumed -1: MAVLink's unknown) and no SYS_STATUS."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from uav_energy.model.params import PHANTOM2_E300, VehicleParams

START_SOC = 0.6
CURVED = replace(
    PHANTOM2_E300,
    pack_count=1,
    battery=replace(
        PHANTOM2_E300.battery,
        internal_resistance_ohm=0.02,
        ocv_soc=(0.0, 0.05, 0.2, 0.5, 0.8, 1.0),
        ocv_cell_v=(3.3, 3.55, 3.7, 3.82, 3.98, 4.2),
    ),
)
NO_CURVE = replace(CURVED, battery=replace(CURVED.battery, ocv_soc=(), ocv_cell_v=()))


def _voltage_only(encode):
    def wrapped(name, s):
        msgs = encode(name, s)
        for m in msgs:
            if name == "BATTERY_STATUS":
                m.battery_remaining = -1
                m.current_consumed = -1
                m.energy_consumed = -1
        return msgs

    return wrapped


@pytest.fixture(scope="module")
def voltage_only_log(tmp_path_factory) -> tuple[Path, float]:
    """(the recorded log, the flight's true end in s)."""
    from uav_energy.logfile.writer import LogWriter
    from uav_energy.missions.builtin import builtin_mission
    from uav_energy.sim.flight import SimOptions
    from uav_energy.sim.vehicle import SyntheticVehicle, VehicleConfig

    path = tmp_path_factory.mktemp("ocv") / "voltage_only.mcap"
    rates = {"SYS_STATUS": 0.0}
    config = VehicleConfig(
        connect="udpout:127.0.0.1:9", speed=0.0, start_unix_s=1.8e9, rates_hz=rates
    )
    options = SimOptions(initial_state_of_charge=(START_SOC,))
    sim = SyntheticVehicle(CURVED, builtin_mission("survey"), options, config)
    sim.encoder.encode = _voltage_only(sim.encoder.encode)  # type: ignore[method-assign]
    with LogWriter(path, source="test") as writer:
        sim.writer = writer
        summary = sim.run()
        sim.write_truth_summary(summary)
    sim.link.close()
    assert summary.empty_time_s is not None
    return path, summary.empty_time_s


def _replay(path: Path, vehicle: VehicleParams):
    from uav_energy.estimator.config import MonitorConfig
    from uav_energy.missions.builtin import builtin_mission
    from uav_energy.pipeline import replay_log
    from uav_energy.sinks.base import Callback

    events = []
    config = MonitorConfig(vehicle=vehicle, mission=builtin_mission("survey"))
    replay_log(path, config, sinks=[Callback(events.append)])
    return events


def _first_fill(events) -> float:
    e = next(e for e in events if e.model is not None and e.model.pack is not None)
    return e.wells.available_charge_as[0] / e.model.pack.drawable_as


def _last_note(events) -> str:
    return next(e.model.note for e in reversed(events) if e.model is not None)


def _mean_end_error_s(events, truth_s: float) -> float:
    ends = [
        e.prediction.predicted_flight_end_s
        for e in events
        if e.prediction.predicted_flight_end_s is not None
        and e.prediction.elapsed_s < 0.3 * truth_s
    ]
    assert ends
    return sum(abs(end - truth_s) for end in ends) / len(ends)


def test_a_voltage_only_pack_at_60_percent_starts_at_60_through_the_ocv_curve(voltage_only_log):
    path, _ = voltage_only_log
    curved = _replay(path, CURVED)
    assert _first_fill(curved) == pytest.approx(START_SOC, abs=0.03)
    note = _last_note(curved)
    assert "placed at 60%" in note and "open-circuit voltage curve" in note


def test_the_curve_brings_the_predicted_flight_end_closer_to_the_truth(voltage_only_log):
    path, truth_s = voltage_only_log
    with_curve = _mean_end_error_s(_replay(path, CURVED), truth_s)
    without = _mean_end_error_s(_replay(path, NO_CURVE), truth_s)
    assert with_curve < 0.5 * without
    assert with_curve < 0.05 * truth_s


def test_without_a_curve_the_monitor_says_why_it_starts_full(voltage_only_log):
    path, _ = voltage_only_log
    events = _replay(path, NO_CURVE)
    note = _last_note(events)
    assert "pack 0 starts full" in note and "no open-circuit voltage curve" in note
    assert all(e.model is None or e.model.pack is None for e in events)


def _first_report(vehicle: VehicleParams, current_a: float, system_status: int):
    """A monitor after a heartbeat and one report of a 30%-full pack's voltage (its
    open-circuit voltage less the sag under ``current_a``), no remaining %, no counter."""
    from uav_energy.estimator.config import MonitorConfig
    from uav_energy.estimator.monitor import EnergyMonitor
    from uav_energy.model.voltage import open_circuit_voltage_v
    from uav_energy.samples import BatterySample, HeartbeatSample

    nan = float("nan")
    b = vehicle.battery
    v = open_circuit_voltage_v(b, 0.3 * b.splitting_factor * b.capacity_as)
    v -= current_a * b.internal_resistance_ohm
    mon = EnergyMonitor(MonitorConfig(vehicle=vehicle))
    mon.update(HeartbeatSample(0, 1, 1, 2, 12, system_status))
    mon.update(BatterySample(1, 1, 0, v, current_a, nan, nan, nan))
    return mon


def test_a_disarmed_vehicle_drawing_a_little_is_at_rest_and_placed_by_its_voltage():
    no_r = replace(CURVED, battery=replace(CURVED.battery, internal_resistance_ohm=0.0))
    disarmed = _first_report(no_r, 1.0, system_status=3)  # MAV_STATE_STANDBY
    fit = disarmed.model_fit()
    assert fit.pack is not None and "placed at 30%" in fit.note and "at rest" in fit.note
    drawable = no_r.battery.splitting_factor * no_r.battery.capacity_as
    assert disarmed.cells.y1[0] == pytest.approx(0.3 * drawable, rel=1e-3)
    armed = _first_report(no_r, 1.0, system_status=4)  # MAV_STATE_ACTIVE, 1 A > 2% of 1C
    assert armed.model_fit().pack is None
    assert "not at rest" in armed.model_fit().note
    assert "no internal resistance" in armed.model_fit().note
