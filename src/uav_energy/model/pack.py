"""N battery packs with roles, as in the experiment: one discharges for flight while
wireless power transfer recharges another; the roles can swap.

A :class:`PackBank` is an immutable value: every step returns a new bank. Each pack is
a KiBaM (:mod:`uav_energy.model.kibam`) advanced in closed form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from enum import Enum

import numpy as np

from uav_energy.errors import InfeasibleError
from uav_energy.model.kibam import (
    KibamState,
    advance,
    check_step,
    flow_rate_per_s,
    profile_states,
    time_to_empty_floats,
    time_to_empty_s,
    wells,
    wells_apply,
    wells_coefficients,
    wells_scalar,
)
from uav_energy.model.params import BatteryParams


class PackRole(Enum):
    DISCHARGING = "discharging"
    CHARGING = "charging"
    IDLE = "idle"


_DISCHARGING, _CHARGING, _IDLE = PackRole.DISCHARGING, PackRole.CHARGING, PackRole.IDLE


@dataclass(frozen=True)
class Pack:
    battery: BatteryParams
    state: KibamState
    role: PackRole

    @property
    def empty(self) -> bool:
        return self.state.available_charge_as <= 0.0


@dataclass(frozen=True)
class PackBank:
    """Packs in a fixed order; at most one discharges (powers the flight) at a time."""

    packs: tuple[Pack, ...]

    @classmethod
    def full(cls, battery: BatteryParams, count: int, *, charging: bool = True) -> PackBank:
        """``count`` full packs: the first discharging, the second charging (if ``charging``)."""
        if count < 1:
            raise InfeasibleError(f"a pack bank needs at least one pack, got {count}")
        roles = [PackRole.DISCHARGING] + [
            PackRole.CHARGING if (i == 1 and charging) else PackRole.IDLE for i in range(1, count)
        ]
        return cls(tuple(Pack(battery, KibamState.full(battery), r) for r in roles))

    def index_of(self, role: PackRole) -> int | None:
        for i, p in enumerate(self.packs):
            if p.role is role:
                return i
        return None

    def with_roles(self, roles: dict[int, PackRole]) -> PackBank:
        packs = list(self.packs)
        for i, role in roles.items():
            packs[i] = Pack(packs[i].battery, packs[i].state, role)
        if sum(p.role is PackRole.DISCHARGING for p in packs) > 1:
            raise InfeasibleError("only one pack can power the flight at a time")
        return PackBank(tuple(packs))

    def swapped(self) -> PackBank:
        """Exchange the discharging and the charging pack (the experiment's alternation)."""
        d, c = self.index_of(PackRole.DISCHARGING), self.index_of(PackRole.CHARGING)
        if d is None or c is None:
            raise InfeasibleError("swap needs one discharging and one charging pack")
        return self.with_roles({d: PackRole.CHARGING, c: PackRole.DISCHARGING})

    def step(
        self, discharge_current_a: float, charge_current_a: float, duration_s: float
    ) -> PackBank:
        """Advance every pack by ``duration_s``: the discharging pack at -discharge current,
        the charging pack at +charge current (capped at its I_ch, 0 once full), idle packs at
        rest. With no charging pack, the harvested charge goes into the discharging pack
        (net current charge - discharge), as with a single pack under DLC. A negative
        discharge current (a decelerating rotor's J dv/dt term) charges the pack."""
        cells = PackCells(self)
        cells.step(discharge_current_a, charge_current_a, duration_s)
        return cells.bank()

    def signed_current_a(
        self, index: int, discharge_current_a: float, charge_current_a: float
    ) -> float:
        """The signed current (positive = charging) pack ``index`` sees under :meth:`step`.

        Charging is capped at I_ch; a full pack takes no net charge. With no charging pack
        the harvest offsets the discharging pack's load.
        """
        has_charging = self.index_of(PackRole.CHARGING) is not None
        p = self.packs[index]
        return _signed_floats(
            p.battery,
            p.role,
            p.state.total_charge_as,
            discharge_current_a,
            charge_current_a,
            has_charging,
        )

    def next_discharging(self, min_available_fraction: float = 0.01) -> PackBank | None:
        """After the discharging pack empties: the bank with the fullest other pack
        discharging and the empty one charging (if that pack was charging) or idle.

        None when no other pack holds more than ``min_available_fraction`` of its available
        well (omega B): a rested empty pack recovers a little charge from its bound well
        (the KiBaM recovery effect), not enough to fly on.
        """
        roles = _next_roles(
            [p.role for p in self.packs],
            [p.state.available_charge_as for p in self.packs],
            [p.battery for p in self.packs],
            min_available_fraction,
        )
        if roles is None:
            return None
        return PackBank(
            tuple(Pack(p.battery, p.state, r) for p, r in zip(self.packs, roles, strict=True))
        )

    def time_to_empty_s(self, discharge_current_a: float, reserve_as: float = 0.0) -> float:
        """Time until the discharging pack's available well reaches the reserve."""
        d = self.index_of(PackRole.DISCHARGING)
        if d is None:
            return math.inf
        p = self.packs[d]
        return time_to_empty_s(p.battery, p.state, -discharge_current_a, reserve_as=reserve_as)


def _signed_floats(
    battery: BatteryParams,
    role: PackRole,
    total_charge_as: float,
    discharge_current_a: float,
    charge_current_a: float,
    has_charging: bool,
) -> float:
    if role is _IDLE:
        return 0.0
    offered = min(charge_current_a, battery.max_charge_current_a)
    full = total_charge_as >= battery.capacity_as
    if role is _DISCHARGING:
        net = -discharge_current_a + (0.0 if has_charging else offered)
        return 0.0 if (full and net > 0) else net
    return 0.0 if full else offered


def _next_roles(
    roles: list[PackRole],
    available_as: list[float],
    batteries: list[BatteryParams],
    min_available_fraction: float,
) -> list[PackRole] | None:
    """The roles of :meth:`PackBank.next_discharging` (None: no pack can take over)."""
    if _DISCHARGING not in roles:
        return None
    d = roles.index(_DISCHARGING)
    candidates = [
        i
        for i, b in enumerate(batteries)
        if i != d and available_as[i] > min_available_fraction * b.splitting_factor * b.capacity_as
    ]
    if not candidates:
        return None
    best = max(candidates, key=available_as.__getitem__)
    out = list(roles)
    out[d] = _CHARGING if roles[best] is _CHARGING else _IDLE
    out[best] = _DISCHARGING
    return out


def flight_time_s(
    bank: PackBank,
    discharge_current_a: float,
    charge_current_a: float = 0.0,
    reserve_as: float = 0.0,
) -> float:
    """Time until no pack can power the flight at a constant load, with the bank's rules:
    the discharging pack runs until its available well reaches ``reserve_as`` (0 = empty),
    then the fullest other pack takes over (:meth:`PackBank.next_discharging`).

    ``charge_current_a`` (DLC) goes to the charging pack, or into the discharging pack when
    none is charging. Returns ``inf`` if the load never empties the packs.

    The same steps as stepping the bank (:meth:`PackBank.step`, ``next_discharging``), on
    plain floats: it runs with every prediction.
    """
    return PackCells(bank).flight_time_s(discharge_current_a, charge_current_a, reserve_as)


@dataclass(frozen=True)
class BankEvent:
    offset_s: float
    kind: str  # "swap" (another pack now discharging) | "empty" (no pack left)
    pack_index: int = -1


def advance_flight(
    bank: PackBank, discharge_current_a: float, charge_current_a: float, duration_s: float
) -> tuple[PackBank, list[BankEvent]]:
    """Advance the bank by ``duration_s`` at a constant load, handing over to the next pack
    where the discharging one empties (exactly, by root finding) and stopping the load when
    none is left. Returns the new bank and what happened, with offsets into the interval."""
    events: list[BankEvent] = []
    cells = PackCells(bank)  # the common case first: no pack empties inside the step
    if cells.step_unless_empty(discharge_current_a, charge_current_a, duration_s):
        return cells.bank(), events
    done = 0.0
    load = discharge_current_a
    swaps_left = len(bank.packs)  # as in flight_time_s: no endless back-and-forth
    while done < duration_s:
        step = duration_s - done
        d = bank.index_of(PackRole.DISCHARGING)
        if d is None or load == 0.0:
            return bank.step(load, charge_current_a, step), events
        p = bank.packs[d]
        signed = bank.signed_current_a(d, load, charge_current_a)
        # y1 has no interior minimum under discharge: positive at the end = positive throughout
        y1_end, _ = wells_scalar(
            p.battery.splitting_factor,
            flow_rate_per_s(p.battery),
            p.state.available_charge_as,
            p.state.bound_charge_as,
            signed,
            step,
        )
        if y1_end > 0.0:
            return bank.step(load, charge_current_a, step), events
        t = min(time_to_empty_s(p.battery, p.state, signed), step)
        bank = bank.step(load, charge_current_a, t)
        done += t
        nxt = bank.next_discharging() if swaps_left > 0 else None
        swaps_left -= 1
        if nxt is None:
            events.append(BankEvent(done, "empty"))
            load = 0.0
        else:
            bank = nxt
            events.append(BankEvent(done, "swap", nxt.index_of(PackRole.DISCHARGING) or 0))
    return bank, events


class PackCells:
    """A bank's wells as mutable floats, for stepping at the sample rate (the monitor
    steps its packs 50 times a second): :meth:`step_unless_empty` is
    :meth:`PackBank.step` (the same :func:`_signed_floats` and closed form, in the same
    order) without a new bank, pack and state per step. :meth:`bank` gives the
    :class:`PackBank` value again."""

    __slots__ = (
        "_bank",
        "_batteries",
        "_coefficients",
        "_d",
        "_has_charging",
        "_ks",
        "_last_step_s",
        "_roles",
        "_ws",
        "y1",
        "y2",
    )

    def __init__(self, bank: PackBank) -> None:
        packs = bank.packs
        self._bank: PackBank | None = bank
        self._batteries = [p.battery for p in packs]
        self._roles = [p.role for p in packs]
        self._ws = [b.splitting_factor for b in self._batteries]
        self._ks = [flow_rate_per_s(b) for b in self._batteries]
        self._d = bank.index_of(PackRole.DISCHARGING)
        self._has_charging = PackRole.CHARGING in self._roles
        self.y1 = [p.state.available_charge_as for p in packs]
        self.y2 = [p.state.bound_charge_as for p in packs]
        self._last_step_s = math.nan
        self._coefficients: list[tuple[float, float, float]] = []

    @property
    def discharging_index(self) -> int | None:
        return self._d

    @property
    def has_charging(self) -> bool:
        """A pack takes the harvest (else the flying pack does: it sees the net current)."""
        return self._has_charging

    @property
    def roles(self) -> tuple[PackRole, ...]:
        return tuple(self._roles)

    @property
    def capacity_as(self) -> float:
        """The packs' capacities B, summed."""
        return sum(b.capacity_as for b in self._batteries)

    def bank(self) -> PackBank:
        """The wells as a :class:`PackBank` (made once per change)."""
        if self._bank is None:
            self._bank = PackBank(
                tuple(
                    Pack(b, KibamState(a, c), r)
                    for b, a, c, r in zip(
                        self._batteries, self.y1, self.y2, self._roles, strict=True
                    )
                )
            )
        return self._bank

    def step(self, discharge_current_a: float, charge_current_a: float, duration_s: float) -> None:
        """:meth:`PackBank.step` on these wells (InfeasibleError for a charge current
        below 0, a duration below 0 or a current or duration that is not finite)."""
        if charge_current_a < 0:
            raise InfeasibleError(f"charge current must be >= 0, got {charge_current_a!r} A")
        self._commit(self._stepped(discharge_current_a, charge_current_a, duration_s, True))

    def step_unless_empty(
        self, discharge_current_a: float, charge_current_a: float, duration_s: float
    ) -> bool:
        """:meth:`step` and True, if the discharging pack's available well is still above
        0 at the end; else change nothing and return False (a hand-over or the end of the
        flight lies inside the step, or an input is not finite: :func:`advance_flight`
        handles or reports those)."""
        d = self._d
        if not (
            d is not None
            and discharge_current_a != 0.0
            and charge_current_a >= 0.0
            and duration_s >= 0.0
            and math.isfinite(duration_s)
            and math.isfinite(discharge_current_a)
        ):
            return False
        new = self._stepped(discharge_current_a, charge_current_a, duration_s, False)
        if not new[d][0] > 0.0:
            return False
        self._commit(new)
        return True

    def _stepped(
        self, discharge_current_a: float, charge_current_a: float, duration_s: float, check: bool
    ) -> list[tuple[float, float]]:
        """The wells after the step (not stored): each pack at its signed current
        (:func:`_signed_floats`) in the closed form, whose exponentials are computed once for
        a run of equal steps (a fixed sample interval). ``check``: raise for an input the
        closed form cannot take (callers that checked already skip it)."""
        has_charging = self._has_charging
        if check:
            for b, r, a, c in zip(self._batteries, self._roles, self.y1, self.y2, strict=True):
                signed = _signed_floats(
                    b, r, a + c, discharge_current_a, charge_current_a, has_charging
                )
                check_step(signed, duration_s)
        if duration_s != self._last_step_s:
            self._last_step_s = duration_s
            self._coefficients = [wells_coefficients(k, duration_s) for k in self._ks]
        return [
            wells_apply(
                w,
                a,
                c,
                _signed_floats(b, r, a + c, discharge_current_a, charge_current_a, has_charging),
                *coefficients,
            )
            for b, r, w, a, c, coefficients in zip(
                self._batteries,
                self._roles,
                self._ws,
                self.y1,
                self.y2,
                self._coefficients,
                strict=True,
            )
        ]

    def _commit(self, wells: list[tuple[float, float]]) -> None:
        for i, (a, c) in enumerate(wells):
            self.y1[i], self.y2[i] = a, c
        self._bank = None

    def flight_time_s(
        self, discharge_current_a: float, charge_current_a: float = 0.0, reserve_as: float = 0.0
    ) -> float:
        """:func:`flight_time_s` of these wells (they are not changed)."""
        if charge_current_a < 0:
            raise InfeasibleError(f"charge current must be >= 0, got {charge_current_a!r} A")
        batteries, ws, ks = self._batteries, self._ws, self._ks
        y1, y2, roles = list(self.y1), list(self.y2), self._roles
        n = len(batteries)
        target = float(reserve_as)
        total = 0.0
        for stage in range(n + 1):
            if _DISCHARGING not in roles:
                return total
            d = roles.index(_DISCHARGING)
            has_charging = _CHARGING in roles
            signs = [
                _signed_floats(b, r, a + c, discharge_current_a, charge_current_a, has_charging)
                for b, r, a, c in zip(batteries, roles, y1, y2, strict=True)
            ]
            if not (math.isfinite(signs[d]) and math.isfinite(target)):
                raise InfeasibleError(
                    f"time to empty needs a finite current and reserve, got {signs[d]!r} A"
                )
            t = time_to_empty_floats(ws[d], ks[d], y1[d], y2[d], signs[d], target)
            if t == math.inf:
                return math.inf
            total += t
            if stage == n:
                return total  # the last hand-over allowed: the wells after it are not needed
            for i in range(n):
                y1[i], y2[i] = wells_scalar(ws[i], ks[i], y1[i], y2[i], signs[i], t)
            nxt = _next_roles(roles, y1, batteries, 0.01)
            if nxt is None:
                return total
            roles = nxt
        return total


def run_profile_flight(
    bank: PackBank,
    segments: list[tuple[float, float]],
    charge_current_a: float = 0.0,
    reserve_as: float = 0.0,
    _handovers_left: int | None = None,
) -> tuple[float | None, PackBank]:
    """Fly a piecewise-constant load profile [(discharge A, duration s), ...] on the bank.

    Returns (the time at which no pack above ``reserve_as`` is left, or None if the profile
    completes; the bank at the end, or at that time). The discharging pack is stepped
    segment by segment in closed form; the other packs hold a constant current over the
    whole profile (rest, or the charge current), so they are advanced once.

    As in :func:`flight_time_s`, the packs take over from each other at most as many times
    as there are packs: two packs at the reserve with a charge current would otherwise
    hand over back and forth in ever shorter turns without end.
    """
    if _handovers_left is None:
        _handovers_left = len(bank.packs)
    d = bank.index_of(PackRole.DISCHARGING)
    if d is None:
        return (0.0 if segments else None), bank
    p = bank.packs[d]
    has_charging = bank.index_of(PackRole.CHARGING) is not None
    offered = 0.0 if has_charging else min(charge_current_a, p.battery.max_charge_current_a)
    y1, y2 = p.state.available_charge_as, p.state.bound_charge_as
    w, k = p.battery.splitting_factor, flow_rate_per_s(p.battery)
    elapsed = 0.0
    first = 0
    if len(segments) > 8:
        # every segment's end state at once; the first that ends at or below the reserve
        # (y1 has no interior minimum under discharge) is where the steps below take over
        loads, durations = zip(*segments, strict=True)
        ends = profile_states(
            p.battery, p.state, offered - np.asarray(loads, dtype=float), durations
        )
        if ends is not None:
            below = np.flatnonzero(ends[0] <= reserve_as)
            first = int(below[0]) if len(below) else len(segments)
            if first > 0:
                y1, y2 = float(ends[0][first - 1]), float(ends[1][first - 1])
                elapsed = float(np.sum(durations[:first]))
    for i, (load, duration) in enumerate(segments[first:], start=first):
        net = -load + offered
        n1, n2 = wells_scalar(w, k, y1, y2, net, duration)
        if n1 > reserve_as:
            y1, y2 = n1, n2
            elapsed += duration
            continue
        t = time_to_empty_s(p.battery, KibamState(y1, y2), net, reserve_as=reserve_as)
        t = min(t, duration)
        a1, a2 = wells(p.battery, y1, y2, net, t)
        at = with_discharging_state(
            bank, d, KibamState(float(a1), float(a2)), elapsed + t, charge_current_a
        )
        nxt = at.next_discharging(min_available_fraction=_reserve_fraction(p, reserve_as))
        if nxt is None or _handovers_left <= 0:
            return elapsed + t, at
        rest = [(load, duration - t), *segments[i + 1 :]]
        t_fail, end_bank = run_profile_flight(
            nxt, rest, charge_current_a, reserve_as, _handovers_left - 1
        )
        return (None if t_fail is None else elapsed + t + t_fail), end_bank
    return None, with_discharging_state(bank, d, KibamState(y1, y2), elapsed, charge_current_a)


def with_discharging_state(
    bank: PackBank, d: int, state: KibamState, elapsed_s: float, charge_current_a: float
) -> PackBank:
    """``bank`` with the flying pack ``d`` at ``state`` and the others advanced over
    ``elapsed_s`` at their constant currents (resting, or charging at ``charge_current_a``)."""
    packs = list(bank.packs)
    for i, q in enumerate(packs):
        if i == d:
            packs[i] = replace(q, state=state)
        else:
            signed = bank.signed_current_a(i, 0.0, charge_current_a)
            packs[i] = replace(q, state=advance(q.battery, q.state, signed, elapsed_s))
    return PackBank(tuple(packs))


def _reserve_fraction(pack: Pack, reserve_as: float) -> float:
    full = pack.battery.splitting_factor * pack.battery.capacity_as
    return max(0.01, reserve_as / full)
