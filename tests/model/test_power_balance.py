"""The power balance along a flight (model.power_balance): a constant power drawn at the
flying pack's open-circuit voltage, which falls as the pack drains; one rule for the
simulator's 0.02 s steps and the pricer's whole stages and holds."""

from __future__ import annotations

import dataclasses
import math

import pytest
from scipy.integrate import solve_ivp

from uav_energy.model.kibam import KibamState, flow_rate_per_s, wells_scalar
from uav_energy.model.pack import PackBank, PackRole, run_profile_flight
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.model.power_balance import (
    Balance,
    advance_flight_at_power,
    balance_of,
    flight_time_at_power_s,
    fly_stretch,
    profile_charge_as,
    run_profile_at_power,
    stretch_current_a,
)
from uav_energy.model.voltage import open_circuit_voltage_v

B = PHANTOM2_E300.battery
P_W = 1430.0
"""About Table I's hover power."""
NO_FLOW = dataclasses.replace(B, rate_constant_per_s=0.0)


def _ode(battery, y1, y2, power_w, other_a, duration_s, floor_as=-math.inf):
    """The reference: the KiBaM's eqs. well1-well2 at i = P / V(y1) + i_other, integrated
    numerically (DOP853, rtol 1e-12); the time y1 reaches ``floor_as`` if it does."""
    w, kf = battery.splitting_factor, battery.rate_constant_per_s

    def rhs(_t, y):
        flow = kf * (y[1] / (1.0 - w) - y[0] / w)
        i = power_w / open_circuit_voltage_v(battery, y[0]) + other_a
        return [-i + flow, -flow]

    def floor(_t, y):
        return y[0] - floor_as

    floor.terminal = True  # type: ignore[attr-defined]
    sol = solve_ivp(
        rhs, (0.0, duration_s), [y1, y2], method="DOP853", rtol=1e-12, atol=1e-9, events=floor
    )
    hit = sol.t_events[0]
    return float(sol.y[0, -1]), float(sol.y[1, -1]), (float(hit[0]) if len(hit) else None)


def _energy_as_volt(battery, a, b):
    """int_b^a V dy1 for the linear open-circuit voltage (exact: Simpson on a quadratic)."""
    mid = 0.5 * (a + b)
    v = open_circuit_voltage_v
    return (a - b) * (v(battery, a) + 4 * v(battery, mid) + v(battery, b)) / 6.0


@pytest.mark.parametrize("duration_s", [0.02, 20.0, 150.0])
def test_with_no_flow_between_the_wells_the_midpoint_current_draws_exactly_the_power(duration_s):
    y1, y2 = 0.7 * 28800.0, 0.2 * 7200.0
    i = stretch_current_a(NO_FLOW, y1, y2, P_W, 0.0, 0.0, duration_s)
    end = y1 - i * duration_s
    assert _energy_as_volt(NO_FLOW, y1, end) == pytest.approx(P_W * duration_s, rel=1e-12)


def _one_pack(state_of_charge: float) -> PackBank:
    return (
        PackBank.full(B, 1)
        if state_of_charge == 1.0
        else PackBank(
            (
                dataclasses.replace(
                    PackBank.full(B, 1).packs[0], state=KibamState.full(B, state_of_charge)
                ),
            )
        )
    )


NOMINAL = Balance(B.nominal_voltage_v, 0.0)


def _priced(power_w: float, other_a: float = 0.0) -> float:
    """The current the pricer gives for ``power_w`` (at the nominal voltage)."""
    return power_w / B.nominal_voltage_v + other_a


def test_a_hold_priced_whole_and_the_simulators_short_steps_draw_the_same():
    bank = _one_pack(0.9)
    balance = Balance(B.nominal_voltage_v, 0.3)
    priced = run_profile_at_power(bank, [(_priced(P_W, 0.3), 100.0)], balance)
    stepped, drawn = bank, 0.0
    for _ in range(5000):  # the simulator's 0.02 s physics steps
        stepped, events, q = advance_flight_at_power(stepped, P_W, 0.3, 0.0, 0.02)
        drawn += q
        assert not events
    assert priced.failed_at_s is None
    # measured 4e-9 apart: the wells' exchange along 5 s pieces (MAX_STRETCH_S)
    assert drawn == pytest.approx(priced.charge_as, rel=1e-8)
    a, b = priced.bank.packs[0].state, stepped.packs[0].state
    assert a.available_charge_as == pytest.approx(b.available_charge_as, rel=1e-8)
    assert a.bound_charge_as == pytest.approx(b.bound_charge_as, rel=1e-8)


def test_a_hold_is_the_kibam_integrated_at_the_power_over_the_falling_voltage():
    bank = _one_pack(0.6)
    y1, y2 = bank.packs[0].state.available_charge_as, bank.packs[0].state.bound_charge_as
    flown = run_profile_at_power(bank, [(_priced(P_W), 60.0)], NOMINAL)
    r1, r2, _ = _ode(B, y1, y2, P_W, 0.0, 60.0)
    end = flown.bank.packs[0].state
    assert end.available_charge_as == pytest.approx(r1, rel=1e-8)  # measured 1e-10
    assert end.bound_charge_as == pytest.approx(r2, rel=1e-8)  # measured 4e-9
    # the current rose as the voltage fell: more than at the start's voltage, all along
    assert flown.charge_as > 60.0 * stretch_current_a(B, y1, y2, P_W, 0.0, 0.0, 0.0) * 1.005


def test_a_hold_cut_at_the_reserve_ends_on_it_when_the_ode_does():
    bank = PackBank(
        (dataclasses.replace(_one_pack(1.0).packs[0], state=KibamState(3000.0, 7000.0)),)
    )
    floor = 500.0
    flown = run_profile_at_power(bank, [(_priced(P_W), 600.0)], NOMINAL, reserve_as=floor)
    _, _, hit = _ode(B, 3000.0, 7000.0, P_W, 0.0, 600.0, floor)
    assert hit is not None and flown.failed_at_s == pytest.approx(hit, rel=1e-9)
    assert flown.bank.packs[0].state.available_charge_as == pytest.approx(floor, abs=1e-6)
    # the same cut for one stretch without an end (a hover until the floor)
    i, t = fly_stretch(B, 3000.0, 7000.0, P_W, 0.0, 0.0, math.inf, floor)
    assert t == pytest.approx(hit, rel=1e-7)
    assert wells_scalar(B.splitting_factor, flow_rate_per_s(B), 3000.0, 7000.0, -i, t)[
        0
    ] == pytest.approx(floor, abs=1e-6)


def test_the_next_pack_flies_the_rest_of_a_step_at_its_own_voltage():
    bank = PackBank.full(B, 2)
    packs = list(bank.packs)
    packs[0] = dataclasses.replace(packs[0], state=KibamState(50.0, 7000.0))
    bank = PackBank(tuple(packs))
    after, events, drawn = advance_flight_at_power(bank, P_W, 0.0, 0.0, 10.0)
    assert [e.kind for e in events] == ["swap"]
    t_swap = events[0].offset_s
    _, _, hit = _ode(B, 50.0, 7000.0, P_W, 0.0, 10.0, 0.0)
    assert t_swap == pytest.approx(hit, rel=1e-9)
    fresh = after.packs[1].state
    y1_full = B.splitting_factor * B.capacity_as
    r1, _, _ = _ode(B, y1_full, B.capacity_as - y1_full, P_W, 0.0, 10.0 - t_swap)
    assert fresh.available_charge_as == pytest.approx(r1, rel=1e-9)
    # the charge drawn: what both wells gave (nothing charges)
    gave = sum(p.state.total_charge_as for p in bank.packs) - sum(
        p.state.total_charge_as for p in after.packs
    )
    assert drawn == pytest.approx(gave, rel=1e-12)
    assert after.packs[1].role is PackRole.DISCHARGING


def test_a_profile_flown_at_power_draws_more_as_the_voltage_falls():
    balance = Balance(B.nominal_voltage_v, 0.0)
    i_nominal = P_W / B.nominal_voltage_v
    profile = [(i_nominal, 50.0)] * 3
    bank = PackBank.full(B, 1)
    flown = run_profile_at_power(bank, profile, balance)
    assert flown.failed_at_s is None
    # full (12.6 V) to ~40% of the available well (11.5 V): above the nominal 11.1 V all
    # along, so less than its price
    assert flown.charge_as < i_nominal * 150.0 * 0.95
    assert flown.charge_as == pytest.approx(profile_charge_as(bank, profile, balance), rel=1e-15)
    gave = bank.packs[0].state.total_charge_as - flown.bank.packs[0].state.total_charge_as
    assert flown.charge_as == pytest.approx(gave, rel=1e-12)


def test_a_hover_to_the_reserve_at_power_is_the_profile_flown_until_it_fails():
    balance = Balance(B.nominal_voltage_v, 0.5)
    i_priced = P_W / B.nominal_voltage_v + 0.5
    bank = PackBank.full(B, 2)
    reserve = 2880.0
    t = flight_time_at_power_s(bank, i_priced, balance, 0.0, reserve)
    flown = run_profile_at_power(bank, [(i_priced, 2 * t)], balance, 0.0, reserve)
    assert flown.failed_at_s == pytest.approx(t, rel=1e-9)
    # both packs flown to their reserve (the second's own, after the hand-over)
    # (the first pack, rested meanwhile, recovers a little from its bound well and flies it)
    y1 = [p.state.available_charge_as for p in flown.bank.packs]
    assert y1 == pytest.approx([reserve, reserve], abs=1.0)
    # each pack flies from 12.6 V down to 10.2 V (the reserve), above the nominal 11.1 V on
    # average: longer than a constant current at the nominal price
    t_nominal, _ = run_profile_flight(bank, [(i_priced, 2 * t)], 0.0, reserve)
    assert t_nominal is not None and t > 1.01 * t_nominal


def test_the_papers_accounting_has_no_balance():
    assert balance_of(PHANTOM2_E300, "paper") is None
    b = balance_of(PHANTOM2_E300, "power_balance")
    assert b is not None and b.power_w(P_W / 11.1 + b.other_current_a) == pytest.approx(P_W)
