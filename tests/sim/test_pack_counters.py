"""Each pack reports its own coulomb counter, as a real BMS does: the net charge drawn from
that pack since the start (discharge minus the charge it received) and its own energy."""

from __future__ import annotations

import dataclasses

import pytest

from tests.sim.test_flight import paper_mission
from uav_energy.logfile.reader import LogReader
from uav_energy.logfile.writer import LogWriter
from uav_energy.missions import load_mission
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.paper.experiment import run_experiment
from uav_energy.sim.flight import FlightEngine, SimOptions
from uav_energy.sim.vehicle import SyntheticVehicle, VehicleConfig

V = PHANTOM2_E300
# the survey without its DLC source (nothing is charged), both packs at 30%: a swap, then
# both empty after ~190 s
NO_DLC = dataclasses.replace(load_mission("survey"), dlc_source_m=None, dlc_source_power_w=None)
TWO_PACKS = SimOptions(pack_count=2, initial_state_of_charge=(0.3, 0.3))


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    path = tmp_path_factory.mktemp("packs") / "packs.mcap"
    sim = SyntheticVehicle(
        V, NO_DLC, TWO_PACKS, VehicleConfig(connect="udpout:127.0.0.1:9", speed=0.0)
    )
    with LogWriter(path, source="test") as w:
        sim.writer = w
        summary = sim.run()
        sim.write_truth_summary(summary)
    sim.link.close()
    last: dict[int, dict] = {}
    with LogReader(path) as r:
        for _, _, d in r.json_messages("/mavlink/BATTERY_STATUS"):
            last[d["id"]] = d
        [(_, _, truth)] = list(r.json_messages("/truth/summary"))
    return sim.last_sample, truth, last


def test_per_pack_consumed_counters_sum_to_the_truths_consumed_charge(flight):
    sample, truth, last = flight
    assert sample.empty_time_s is not None and len(last) == 2
    on_wire = [last[i]["current_consumed"] * 3.6 for i in (0, 1)]
    assert all(q > 0.4 * sum(on_wire) for q in on_wire)  # each pack gave its share
    assert sum(on_wire) == pytest.approx(truth["consumed_charge_as"], rel=1e-3)
    in_truth = [p.consumed_charge_as for p in sample.packs]
    assert in_truth == pytest.approx(on_wire, abs=3.6)  # the wire's 1 mAh resolution
    assert sum(in_truth) == pytest.approx(sample.consumed_charge_as, rel=1e-9)


def test_per_pack_energy_counters_sum_to_the_flights_energy(flight):
    sample, _, last = flight
    # the flight's counter prices a whole step at the voltage of the pack that started it,
    # a pack's its own: they part only over the steps where one pack hands over to the next
    assert sum(p.consumed_energy_j for p in sample.packs) == pytest.approx(
        sample.consumed_energy_j, rel=1e-4
    )
    on_wire = sum(last[i]["energy_consumed"] * 100.0 for i in (0, 1))  # hJ
    assert on_wire == pytest.approx(sample.consumed_energy_j, rel=1e-3)


def test_each_counter_is_its_packs_net_charge_drawn():
    eng = FlightEngine(V, NO_DLC, TWO_PACKS)
    eng.advance(150.0)
    s = eng.sample()
    for p in s.packs:
        drawn = 0.3 * V.battery.capacity_as - (p.available_charge_as + p.bound_charge_as)
        assert p.consumed_charge_as == pytest.approx(drawn, rel=1e-12)


def test_a_pack_being_charged_counts_down():
    """The paper's flight: pack 2, at 50%, takes the DLC harvest (up to I_ch = 10 A) on the
    way and in the 20 s hover: its counter falls by what it took."""
    eng = FlightEngine(V, paper_mission(), SimOptions(initial_state_of_charge=(1.0, 0.5)))
    received = 0.0
    for _ in range(round((float(run_experiment().plan.travel_time_s) + 20.0) / 0.01)):
        eng.advance(0.01)
        received += eng.sample().packs[1].current_a * 0.01
    flying, charging = eng.sample().packs
    assert flying.consumed_charge_as > 0 and flying.consumed_energy_j > 0
    assert received > 10.0 * 20.0 * 0.99  # the hover alone: 200 As
    assert charging.consumed_charge_as == pytest.approx(-received, rel=1e-3)
    assert charging.consumed_energy_j < 0


def _fly_sampling(mission, step_s: float):
    """The survey flown as bundled (2 full packs, the second charging) until empty, sampled
    every ``step_s``: the last sample, and the charge the charging pack took as its reported
    current says (integrated over the samples)."""
    eng = FlightEngine(V, mission, SimOptions())
    taken = 0.0
    while eng.empty_time_s is None:
        eng.advance(step_s)
        s = eng.sample()
        for p in s.packs:
            if p.role == "charging":
                full = p.available_charge_as + p.bound_charge_as >= V.battery.capacity_as
                laser = 0.0 if full else min(s.charge_current_a, V.battery.max_charge_current_a)
                assert p.current_a == pytest.approx(laser, abs=1e-12)  # the laser's, only
                taken += p.current_a * step_s
    return s, taken


def test_the_idle_packs_charging_current_is_the_laser_at_home_and_the_packs_balance_the_draw():
    """The bundled survey has a 300 W DLC source at home: the pack not flying charges from it
    (4.3 A near home, 2.6 A on the far lanes; the paper's "WPT recharges the other"), nothing flows
    from the flying pack to it. So the packs' counters fall short of what the vehicle drew
    by what the laser put in: measured 58663.8 - 57587.6 = 1076.18 As, the charging current
    integrated over 0.1 s samples 1076.2 As."""
    s, taken = _fly_sampling(load_mission("survey"), 0.1)
    packs = sum(p.consumed_charge_as for p in s.packs)
    assert taken > 1000.0
    assert s.consumed_charge_as - packs == pytest.approx(taken, rel=2e-3)


def test_with_nothing_charging_from_outside_the_packs_counters_sum_to_what_the_vehicle_drew():
    s, taken = _fly_sampling(NO_DLC, 1.0)
    assert taken == 0.0
    assert sum(p.consumed_charge_as for p in s.packs) == pytest.approx(
        s.consumed_charge_as, rel=1e-12
    )
