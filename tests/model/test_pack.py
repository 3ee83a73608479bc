"""Packs with roles: one powers the flight while WPT charges another; roles swap."""

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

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


def _flight_time_by_stepping(bank: PackBank, load: float, charge: float, reserve: float) -> float:
    """flight_time_s's rule spelled out with the bank's own operations (step, then
    next_discharging), pack by pack: the reference the float implementation must match."""
    import math

    from uav_energy.model.kibam import time_to_empty_s

    total = 0.0
    for _ in range(len(bank.packs) + 1):
        d = bank.index_of(PackRole.DISCHARGING)
        if d is None:
            return total
        p = bank.packs[d]
        t = time_to_empty_s(
            p.battery, p.state, bank.signed_current_a(d, load, charge), reserve_as=reserve
        )
        if math.isinf(t):
            return math.inf
        total += t
        nxt = bank.step(load, charge, t).next_discharging()
        if nxt is None:
            return total
        bank = nxt
    return total


@settings(max_examples=150, deadline=None)
@given(
    st.integers(1, 3),
    st.lists(st.floats(0.05, 1.0), min_size=3, max_size=3),
    st.lists(st.sampled_from(list(PackRole)), min_size=3, max_size=3),
    st.floats(0.0, 150.0),
    st.floats(0.0, 15.0),
    st.sampled_from([0.0, 500.0]),
)
def test_flight_time_on_floats_takes_the_same_steps_as_the_bank(
    count: int,
    fills: list[float],
    roles: list[PackRole],
    load: float,
    charge: float,
    reserve: float,
) -> None:
    from uav_energy.model.kibam import KibamState
    from uav_energy.model.pack import Pack, flight_time_s

    packs = [Pack(B, KibamState.full(B, f), r) for f, r in zip(fills, roles, strict=True)][:count]
    if sum(p.role is PackRole.DISCHARGING for p in packs) > 1:
        packs = [Pack(p.battery, p.state, PackRole.IDLE) if i else p for i, p in enumerate(packs)]
    bank = PackBank(tuple(packs))
    want = _flight_time_by_stepping(bank, load, charge, reserve)
    got = flight_time_s(bank, load, charge, reserve)
    assert got == pytest.approx(want, rel=1e-12, abs=1e-9)


@settings(max_examples=120, deadline=None)
@given(
    st.integers(1, 3),
    st.floats(0.3, 1.0),
    st.floats(0.0, 8.0),
    st.floats(0.0, 0.3),
    st.lists(st.tuples(st.floats(-5.0, 120.0), st.floats(0.0, 300.0)), min_size=9, max_size=80),
)
def test_a_profile_flies_the_same_vectorised_as_step_by_step(
    count, soc, charge, reserve_fraction, segments
):
    """run_profile_flight finds the segment where the reserve is reached from every
    segment's end state at once; the time it fails and the bank at the end are those of
    stepping every segment in turn (the vectorisation switched off)."""
    from uav_energy.model import pack as pack_module
    from uav_energy.model.kibam import KibamState

    battery = PHANTOM2_E300.battery
    full = PackBank.full(battery, count)
    bank = PackBank(
        tuple(
            pack_module.Pack(p.battery, KibamState.full(battery, soc), p.role) for p in full.packs
        )
    )
    reserve = reserve_fraction * battery.splitting_factor * battery.capacity_as
    fast = pack_module.run_profile_flight(bank, segments, charge, reserve)
    with pytest.MonkeyPatch.context() as m:
        m.setattr(pack_module, "profile_states", lambda *a, **k: None)
        slow = pack_module.run_profile_flight(bank, segments, charge, reserve)
    # a pack that ends exactly at the hand-over threshold (the reserve) takes over or not
    # by the last bit of its charge: a knife edge either way, not a difference to test
    threshold = max(0.01, reserve / (battery.splitting_factor * battery.capacity_as))
    threshold *= battery.splitting_factor * battery.capacity_as
    assume(
        all(
            abs(p.state.available_charge_as - threshold) > 1e-6 * battery.capacity_as
            for result in (fast, slow)
            for p in result[1].packs
        )
    )
    assert (fast[0] is None) == (slow[0] is None)
    if fast[0] is not None:
        assert fast[0] == pytest.approx(slow[0], rel=1e-9, abs=1e-6)
    for a, b in zip(fast[1].packs, slow[1].packs, strict=True):
        assert a.role is b.role
        assert a.state.available_charge_as == pytest.approx(b.state.available_charge_as, abs=1e-6)
        assert a.state.bound_charge_as == pytest.approx(b.state.bound_charge_as, abs=1e-6)
