"""Packs with roles: one powers the flight while WPT charges another; roles swap."""

import pytest

from uav_energy.errors import InfeasibleError
from uav_energy.model.pack import PackBank, PackRole
from uav_energy.model.params import PHANTOM2_E300

B = PHANTOM2_E300.battery


def test_discharge_one_charge_the_other_then_swap():
    bank = PackBank.full(B, 2).step(100.0, 0.0, 60.0)
    assert bank.packs[0].state.total_charge_as == pytest.approx(B.capacity_as - 6000.0)
    bank = bank.swapped().step(50.0, 10.0, 30.0)
    assert bank.packs[0].role is PackRole.CHARGING and bank.packs[1].role is PackRole.DISCHARGING
    assert bank.packs[0].state.total_charge_as == pytest.approx(B.capacity_as - 6000.0 + 300.0)
    assert bank.packs[1].state.total_charge_as == pytest.approx(B.capacity_as - 1500.0)


def test_charging_is_capped_at_i_ch_and_stops_when_full():
    bank = PackBank.full(B, 2).step(100.0, 0.0, 10.0).swapped().step(0.0, 25.0, 10.0)
    # pack 0 charged at I_ch = 10 A, not 25 A; pack 1 (full) charges nothing
    assert bank.packs[0].state.total_charge_as == pytest.approx(B.capacity_as - 1000.0 + 100.0)


def test_time_to_empty_follows_the_discharging_pack():
    bank = PackBank.full(B, 2)
    assert bank.time_to_empty_s(100.0) == pytest.approx(bank.swapped().time_to_empty_s(100.0))
    drained = bank.step(100.0, 0.0, 100.0)
    assert drained.time_to_empty_s(100.0) < bank.time_to_empty_s(100.0)


def test_two_discharging_packs_are_refused():
    with pytest.raises(InfeasibleError):
        PackBank.full(B, 2).with_roles({1: PackRole.DISCHARGING})


def test_single_pack_takes_the_harvest_as_a_net_current():
    bank = PackBank.full(B, 1).step(100.0, 0.0, 10.0).step(30.0, 10.0, 10.0)
    assert bank.packs[0].state.total_charge_as == pytest.approx(B.capacity_as - 1000.0 - 200.0)


def test_empty_pack_hands_over_to_the_fullest_other_pack():
    bank = PackBank.full(B, 2)
    t = bank.time_to_empty_s(100.0)
    drained = bank.step(100.0, 0.0, t)
    assert drained.packs[0].state.available_charge_as == pytest.approx(0.0, abs=1e-6)
    nxt = drained.next_discharging()
    assert nxt is not None
    assert nxt.packs[1].role is PackRole.DISCHARGING and nxt.packs[0].role is PackRole.CHARGING
    both_empty = nxt.step(100.0, 0.0, nxt.time_to_empty_s(100.0))
    assert both_empty.next_discharging() is None


def test_flight_time_of_a_bank_adds_the_packs_in_turn():
    from uav_energy.model.pack import flight_time_s

    one = PackBank.full(B, 1)
    two = PackBank.full(B, 2, charging=False)
    t1 = flight_time_s(one, 100.0)
    t2 = flight_time_s(two, 100.0)
    assert t1 == pytest.approx(one.time_to_empty_s(100.0), rel=1e-12)
    # the second pack rested meanwhile (no change at equilibrium): the time doubles
    assert t2 == pytest.approx(2 * t1, rel=1e-9)
    assert flight_time_s(one, 100.0, reserve_as=2880.0) < t1
    assert flight_time_s(one, 5.0, charge_current_a=10.0) == float("inf")
