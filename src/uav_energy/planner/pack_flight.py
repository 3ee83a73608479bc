"""The packs flown along a priced route: the planner's bank, time and charge drawn at each
point, with :func:`~uav_energy.model.pack.run_profile_flight` (the paper's accounting) or
:func:`~uav_energy.model.power_balance.run_profile_at_power` (the power balance: the
priced currents drawn at the flying pack's voltage)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

from uav_energy.model.pack import PackBank, run_profile_flight
from uav_energy.model.power_balance import (
    Balance,
    drawn_when_empty_as,
    remaining_after,
    run_profile_at_power,
)


class PackState(NamedTuple):
    """The packs at a point of the route: the bank, the time flown, and when (if ever) the
    last pack above the reserve ran out on the way there."""

    bank: PackBank
    time_s: float
    failed_at_s: float | None = None
    charge_as: float = 0.0
    """The charge drawn on the way (the power balance's, at the packs' voltages; past a
    failure at the empty pack's voltage); the paper's is the priced currents' sum."""


def fly(
    state: PackState,
    segments: Sequence[tuple[float, float]],
    charge_a: float,
    reserve_as: float,
    balance: Balance | None = None,
) -> PackState:
    """``state`` after flying ``segments`` [(discharge A, s), ...] with a DLC charge current
    (:func:`run_profile_flight`; with a ``balance``, at the power each stands for and the
    flying pack's voltage: :func:`run_profile_at_power`); past a failure only the time
    runs on."""
    duration = float(sum(d for _, d in segments))
    if state.failed_at_s is not None or not segments:
        charge = state.charge_as + _drawn_when_empty_as(state.bank, segments, balance)
        return PackState(state.bank, state.time_s + duration, state.failed_at_s, charge)
    if balance is not None:
        flown = run_profile_at_power(state.bank, segments, balance, charge_a, reserve_as)
        t_fail, bank, drawn = flown.failed_at_s, flown.bank, flown.charge_as
        if t_fail is not None:
            drawn += _drawn_when_empty_as(bank, remaining_after(segments, t_fail), balance)
    else:
        t_fail, bank = run_profile_flight(state.bank, list(segments), charge_a, reserve_as)
        drawn = float(sum(i * d for i, d in segments))
    failed = None if t_fail is None else state.time_s + t_fail
    return PackState(bank, state.time_s + duration, failed, state.charge_as + drawn)


def _drawn_when_empty_as(
    bank: PackBank, segments: Sequence[tuple[float, float]], balance: Balance | None
) -> float:
    """The charge of ``segments`` with no pack left to fly them: the priced currents
    (paper), or the power at an empty pack's voltage (the power balance)."""
    if balance is None:
        return float(sum(i * d for i, d in segments))
    return drawn_when_empty_as(bank.packs[0].battery, segments, balance)


def state_of_charge(bank: PackBank) -> float:
    """All packs' charge (available + bound) over their capacities, as the monitor's."""
    total = sum(p.state.available_charge_as + p.state.bound_charge_as for p in bank.packs)
    return total / sum(p.battery.capacity_as for p in bank.packs)
