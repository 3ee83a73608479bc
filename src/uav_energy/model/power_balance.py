"""The power balance along a flight: the pack's voltage falls as it drains, so a constant
electrical power draws a rising current.

In the power-balance current mode (:mod:`uav_energy.model.load`) the battery current is
i = P / V + i_other: P the rotors' and the radio's electrical power (sum e_r i_r + P_U)
through ideal ESCs, V the flying pack's open-circuit voltage
(:func:`~uav_energy.model.voltage.open_circuit_voltage_v`, linear in the available well
y1), i_other the avionics current drawn as such. The current then depends on the state,
which the current changes: a KiBaM under i(y1).

One rule solves it, for the simulator's physics steps and for the pricer's stages and holds
alike: over a stretch of duration h at constant P, the constant current i that satisfies
i = P / V(y1 at h/2 under i) + i_other (the implicit midpoint, :func:`stretch_current_a`,
solved by fixed-point iteration). With k' -> 0 (y1 falls linearly under a constant
current) and i_other = 0 it is exact whatever h: the energy a pack gives from y1 = a to b is
int V dy1, quadratic in y1 because V is linear in it, so it equals (a - b) V((a + b) / 2),
which is i h V(midpoint) = P h. Table I's k' = 4.7e-6 /s adds an error that grows with
the square of h: stretches are flown in pieces of at most :data:`MAX_STRETCH_S`. Where y1
reaches a floor (the reserve, or 0: the pack hands over) inside a stretch, the stretch is
cut there and solved again up to the cut (:func:`fly_stretch`), so the next pack starts at
its own voltage.

A load profile priced at the nominal voltage (the pricer's currents, ``(i, s)`` pairs) is
flown here as the power it stands for: P = (i - i_other) e_nom (:class:`Balance`).

The I R_int sag is not fed back into the current (the simulator's convention, stated in
docs/model.md): with Table I's 1.4 kW hover a pack with R_int = 25 mOhm could not deliver
the power at all near empty (V^2 / 4 R_int = 980 W at 9.9 V).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from uav_energy.model.kibam import (
    KibamState,
    flow_rate_per_s,
    time_to_empty_floats,
    wells_apply,
    wells_coefficients,
    wells_scalar,
)
from uav_energy.model.load import CurrentMode
from uav_energy.model.pack import BankEvent, PackBank, PackRole, with_discharging_state
from uav_energy.model.params import BatteryParams, VehicleParams
from uav_energy.model.voltage import open_circuit_voltage_v

MAX_STRETCH_S = 5.0
"""Longer stretches are flown in pieces of at most this: the midpoint's only error, the
wells' exchange along the path (k' = 4.7e-6 /s), grows with the square of the piece (one
60 s piece: 1.5e-7 of the bound well's exchange and of the charge drawn; 5 s pieces:
4e-9, measured against the ODE and the simulator's 0.02 s steps in
tests/model/test_power_balance.py)."""
MAX_ITERATIONS = 60
REL_TOL = 1e-13
"""The fixed points stop when the current moves by less than this, relatively (they
contract by about (P / V^2) (dV/dy1) i h / 2 per iteration: 1e-3 for a 20 s hold)."""


@dataclass(frozen=True)
class Balance:
    """How a load priced at ``reference_voltage_v`` is drawn in the power balance: a
    priced current i stands for the power (i - ``other_current_a``) x reference voltage,
    drawn at the pack's voltage, plus ``other_current_a`` as it is."""

    reference_voltage_v: float
    other_current_a: float

    def power_w(self, priced_current_a: float) -> float:
        return (priced_current_a - self.other_current_a) * self.reference_voltage_v


def balance_of(vehicle: VehicleParams, mode: CurrentMode) -> Balance | None:
    """The pricer's currents as the power balance draws them (None: the paper's
    accounting, whose currents do not depend on the pack's voltage)."""
    if mode != "power_balance":
        return None
    return Balance(vehicle.battery.nominal_voltage_v, vehicle.avionics.current_a)


def stretch_current_a(
    battery: BatteryParams,
    y1: float,
    y2: float,
    power_w: float,
    other_current_a: float,
    offered_a: float,
    duration_s: float,
) -> float:
    """The constant discharge current over ``duration_s`` at ``power_w`` (see the module):
    i = P / V(y1 halfway, under offered - i) + i_other. ``offered_a`` is the charge current
    this pack takes at the same time (DLC into the flying pack), ``duration_s`` may be 0
    (the current at the state itself)."""
    i = power_w / open_circuit_voltage_v(battery, y1) + other_current_a
    if power_w == 0.0 or not duration_s > 0.0 or not math.isfinite(duration_s):
        return i
    w, k = battery.splitting_factor, flow_rate_per_s(battery)
    coefficients = wells_coefficients(k, 0.5 * duration_s)
    for _ in range(MAX_ITERATIONS):
        mid, _ = wells_apply(w, y1, y2, offered_a - i, *coefficients)
        nxt = power_w / open_circuit_voltage_v(battery, mid) + other_current_a
        if abs(nxt - i) <= REL_TOL * abs(nxt):
            return nxt
        i = nxt
    return i


def fly_stretch(
    battery: BatteryParams,
    y1: float,
    y2: float,
    power_w: float,
    other_current_a: float,
    offered_a: float,
    duration_s: float,
    floor_as: float,
) -> tuple[float, float]:
    """(current, time flown): the stretch flown whole, or up to where y1 reaches
    ``floor_as`` (time flown < ``duration_s``, which may be ``inf``: until the floor, or
    ``inf`` if the load never gets there). The current is :func:`stretch_current_a` of the
    part flown: cut at the floor, both are solved together."""
    w, k = battery.splitting_factor, flow_rate_per_s(battery)
    i = stretch_current_a(battery, y1, y2, power_w, other_current_a, offered_a, duration_s)
    if math.isfinite(duration_s):
        end, _ = wells_scalar(w, k, y1, y2, offered_a - i, duration_s)
        if end > floor_as:
            return i, duration_s
    t = duration_s
    for _ in range(MAX_ITERATIONS):
        t = min(time_to_empty_floats(w, k, y1, y2, offered_a - i, floor_as), duration_s)
        if t == math.inf:
            return i, t
        nxt = stretch_current_a(battery, y1, y2, power_w, other_current_a, offered_a, t)
        if abs(nxt - i) <= REL_TOL * abs(nxt):
            i = nxt
            break
        i = nxt
    return i, min(time_to_empty_floats(w, k, y1, y2, offered_a - i, floor_as), duration_s)


def flying_intake_a(bank: PackBank, index: int, charge_current_a: float) -> float:
    """The charge the flying pack takes itself: the harvest when no pack is charging
    (as :meth:`PackBank.signed_current_a`)."""
    if bank.index_of(PackRole.CHARGING) is not None:
        return 0.0
    return min(charge_current_a, bank.packs[index].battery.max_charge_current_a)


def advance_flight_at_power(
    bank: PackBank,
    power_w: float,
    other_current_a: float,
    charge_current_a: float,
    duration_s: float,
) -> tuple[PackBank, list[BankEvent], float]:
    """:func:`~uav_energy.model.pack.advance_flight` at a constant power: the bank after
    ``duration_s``, the hand-overs and the end (offsets into the interval), and the charge
    the flight drew (the discharge current integrated). Where the flying pack empties the
    stretch is cut and the next pack flies the rest at its own voltage."""
    events: list[BankEvent] = []
    done = drawn = 0.0
    swaps_left = len(bank.packs)  # as advance_flight: no endless back-and-forth
    while done < duration_s:
        rest = min(duration_s - done, MAX_STRETCH_S)
        d = bank.index_of(PackRole.DISCHARGING)
        if d is None or (events and events[-1].kind == "empty"):
            return bank.step(0.0, charge_current_a, rest), events, drawn
        p = bank.packs[d]
        i, t = fly_stretch(
            p.battery,
            p.state.available_charge_as,
            p.state.bound_charge_as,
            power_w,
            other_current_a,
            flying_intake_a(bank, d, charge_current_a),
            rest,
            0.0,
        )
        bank = bank.step(i, charge_current_a, t)
        drawn += i * t
        done += t
        if t >= rest:
            continue
        nxt = bank.next_discharging() if swaps_left > 0 else None
        swaps_left -= 1
        if nxt is None:
            events.append(BankEvent(done, "empty"))
        else:
            bank = nxt
            events.append(BankEvent(done, "swap", nxt.index_of(PackRole.DISCHARGING) or 0))
    return bank, events, drawn


@dataclass(frozen=True)
class ProfileFlight:
    """A priced profile flown in the power balance (:func:`run_profile_at_power`)."""

    failed_at_s: float | None
    """When no pack above the floor was left; None: the profile was flown to its end."""
    bank: PackBank
    """At the end, or at the failure."""
    charge_as: float
    """The charge the flight drew (at the packs' voltages) up to the end or the failure."""


def run_profile_at_power(
    bank: PackBank,
    segments: Sequence[tuple[float, float]],
    balance: Balance,
    charge_current_a: float = 0.0,
    reserve_as: float = 0.0,
) -> ProfileFlight:
    """:func:`~uav_energy.model.pack.run_profile_flight` for a profile priced at the
    nominal voltage [(i, s), ...], each stretch drawn at its power (:class:`Balance`) at the
    flying pack's voltage: the flying pack runs to ``reserve_as``, the next takes over (at
    most as many times as there are packs), the packs not flying hold their constant
    current over the whole profile (rest, or the charge current)."""
    loads = [(balance.power_w(i), piece) for i, s in segments for piece in pieces_s(s)]
    return _fly_loads(
        bank, loads, balance.other_current_a, charge_current_a, reserve_as, len(bank.packs)
    )


def pieces_s(duration_s: float) -> list[float]:
    """``duration_s`` in equal pieces of at most :data:`MAX_STRETCH_S`."""
    if not duration_s > MAX_STRETCH_S:
        return [duration_s]
    n = math.ceil(duration_s / MAX_STRETCH_S)
    return [duration_s / n] * n


def _fly_loads(
    bank: PackBank,
    loads: list[tuple[float, float]],
    other_current_a: float,
    charge_current_a: float,
    reserve_as: float,
    handovers_left: int,
) -> ProfileFlight:
    d = bank.index_of(PackRole.DISCHARGING)
    if d is None:
        return ProfileFlight(0.0 if loads else None, bank, 0.0)
    b = bank.packs[d].battery
    w, k = b.splitting_factor, flow_rate_per_s(b)
    offered = flying_intake_a(bank, d, charge_current_a)
    y1, y2 = bank.packs[d].state.available_charge_as, bank.packs[d].state.bound_charge_as
    elapsed = drawn = 0.0
    for n, (power, duration) in enumerate(loads):
        i, t = fly_stretch(b, y1, y2, power, other_current_a, offered, duration, reserve_as)
        y1, y2 = wells_scalar(w, k, y1, y2, offered - i, t)
        elapsed += t
        drawn += i * t
        if t >= duration:
            continue
        at = with_discharging_state(bank, d, KibamState(y1, y2), elapsed, charge_current_a)
        full = w * b.capacity_as
        nxt = at.next_discharging(min_available_fraction=max(0.01, reserve_as / full))
        if nxt is None or handovers_left <= 0:
            return ProfileFlight(elapsed, at, drawn)
        rest = [(power, duration - t), *loads[n + 1 :]]
        sub = _fly_loads(
            nxt, rest, other_current_a, charge_current_a, reserve_as, handovers_left - 1
        )
        failed = None if sub.failed_at_s is None else elapsed + sub.failed_at_s
        return ProfileFlight(failed, sub.bank, drawn + sub.charge_as)
    end = with_discharging_state(bank, d, KibamState(y1, y2), elapsed, charge_current_a)
    return ProfileFlight(None, end, drawn)


def profile_charge_as(
    bank: PackBank,
    segments: Sequence[tuple[float, float]],
    balance: Balance,
    charge_current_a: float = 0.0,
) -> float:
    """The charge a profile priced at the nominal voltage draws in the power balance,
    flown on ``bank`` with the hand-overs where each pack empties (as the simulator flies);
    what is left when no pack is, at an empty pack's voltage (:func:`drawn_when_empty_as`)."""
    flown = run_profile_at_power(bank, segments, balance, charge_current_a, 0.0)
    if flown.failed_at_s is None:
        return flown.charge_as
    rest = remaining_after(segments, flown.failed_at_s)
    return flown.charge_as + drawn_when_empty_as(bank.packs[0].battery, rest, balance)


def remaining_after(
    segments: Sequence[tuple[float, float]], time_s: float
) -> list[tuple[float, float]]:
    """What of a profile [(i, s), ...] is left ``time_s`` into it."""
    out, start = [], 0.0
    for i, d in segments:
        if start + d > time_s:
            out.append((i, start + d - max(time_s, start)))
        start += d
    return out


def drawn_when_empty_as(
    battery: BatteryParams, segments: Sequence[tuple[float, float]], balance: Balance
) -> float:
    """The charge of a profile with no pack left to fly it: the power at an empty pack's
    voltage (3.3 V a cell, where the open-circuit voltage stops), as a price."""
    empty_v = open_circuit_voltage_v(battery, 0.0)
    return float(
        sum((balance.power_w(i) / empty_v + balance.other_current_a) * d for i, d in segments)
    )


def flight_time_at_power_s(
    bank: PackBank,
    priced_current_a: float,
    balance: Balance,
    charge_current_a: float = 0.0,
    reserve_as: float = 0.0,
) -> float:
    """:func:`~uav_energy.model.pack.flight_time_s` at the power a current priced at the
    nominal voltage stands for (a hover after the mission): until no pack above
    ``reserve_as`` is left, the next pack taking over where one reaches it; ``inf`` if the
    load never empties them."""
    power = balance.power_w(priced_current_a)
    total = 0.0
    n = len(bank.packs)
    for stage in range(n + 1):
        d = bank.index_of(PackRole.DISCHARGING)
        if d is None:
            return total
        p = bank.packs[d]
        offered = flying_intake_a(bank, d, charge_current_a)
        y1, y2 = p.state.available_charge_as, p.state.bound_charge_as
        args = (power, balance.other_current_a, offered)
        if fly_stretch(p.battery, y1, y2, *args, math.inf, reserve_as)[1] == math.inf:
            return math.inf  # the harvest outlasts the load
        t = MAX_STRETCH_S
        while t >= MAX_STRETCH_S:  # in pieces, to the reserve
            i, t = fly_stretch(p.battery, y1, y2, *args, MAX_STRETCH_S, reserve_as)
            bank = bank.step(i, charge_current_a, t)
            y1, y2 = bank.packs[d].state.available_charge_as, bank.packs[d].state.bound_charge_as
            total += t
        if stage == n:
            return total
        nxt = bank.next_discharging(0.01)
        if nxt is None:
            return total
        bank = nxt
    return total
