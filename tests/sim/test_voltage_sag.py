"""The simulator's pack voltage sags by I R_int under load, as a real pack's does: what the
pack-health fit (:mod:`uav_energy.fleet.pack_health`) reads the internal resistance from."""

from __future__ import annotations

import dataclasses

import pytest

from tests.sim.test_pack_counters import NO_DLC
from uav_energy.model import voltage
from uav_energy.model.kibam import KibamState
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.sim.flight import FlightEngine

R_OHM = 0.025
AGED = dataclasses.replace(
    PHANTOM2_E300, battery=dataclasses.replace(PHANTOM2_E300.battery, internal_resistance_ohm=R_OHM)
)


def _flown(vehicle, seconds: float):
    eng = FlightEngine(vehicle, NO_DLC)
    eng.advance(seconds)
    return eng.sample()


@pytest.mark.parametrize("seconds", [5.0, 40.0, 90.0])
def test_the_telemetry_voltage_is_the_open_circuit_voltage_less_i_r(seconds):
    s = _flown(AGED, seconds)
    p = s.packs[s.active_pack]
    ocv = voltage.terminal_voltage_v(
        AGED.battery, KibamState(p.available_charge_as, p.bound_charge_as)
    )
    discharge_a = -p.current_a
    assert discharge_a > 50.0  # flying: the sag is well above the float noise
    assert p.voltage_v == pytest.approx(ocv - discharge_a * R_OHM, abs=1e-9)


def test_an_ideal_pack_does_not_sag_and_an_aged_one_flies_the_same_currents():
    ideal, aged = _flown(PHANTOM2_E300, 40.0), _flown(AGED, 40.0)
    assert aged.discharge_current_a == pytest.approx(ideal.discharge_current_a, rel=1e-12)
    sag = ideal.packs[0].voltage_v - aged.packs[0].voltage_v
    assert sag == pytest.approx(aged.discharge_current_a * R_OHM, rel=1e-9)


def test_the_energy_counters_count_at_the_sagging_terminal_voltage():
    ideal, aged = FlightEngine(PHANTOM2_E300, NO_DLC), FlightEngine(AGED, NO_DLC)
    heat_j, dt = 0.0, 0.05
    for _ in range(1200):  # 60 s: the I^2 R_int heat summed over short steps
        ideal.advance(dt)
        aged.advance(dt)
        heat_j += aged.sample().discharge_current_a ** 2 * R_OHM * dt
    i, a = ideal.sample(), aged.sample()
    # the same charge drawn, less energy delivered at the terminals: the heat
    assert a.consumed_charge_as == pytest.approx(i.consumed_charge_as, rel=1e-12)
    assert i.consumed_energy_j - a.consumed_energy_j == pytest.approx(heat_j, rel=0.02)
    assert sum(p.consumed_energy_j for p in a.packs) == pytest.approx(a.consumed_energy_j, rel=1e-4)
