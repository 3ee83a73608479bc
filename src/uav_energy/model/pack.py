"""N battery packs with roles, as in the experiment: one discharges for flight while
wireless power transfer recharges another; the roles can swap.

A :class:`PackBank` is an immutable value: every step returns a new bank. Each pack is
a KiBaM (:mod:`uav_energy.model.kibam`) advanced in closed form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from enum import Enum

from uav_energy.errors import InfeasibleError
from uav_energy.model.kibam import KibamState, advance, time_to_empty_s
from uav_energy.model.params import BatteryParams


class PackRole(Enum):
    DISCHARGING = "discharging"
    CHARGING = "charging"
    IDLE = "idle"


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
            packs[i] = replace(packs[i], role=role)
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
        the charging pack at +charge current (capped at its I_ch), idle packs at rest."""
        if discharge_current_a < 0 or charge_current_a < 0:
            raise InfeasibleError(
                "step takes magnitudes: discharge and charge currents must be >= 0 "
                f"(got {discharge_current_a!r} A, {charge_current_a!r} A)"
            )
        out = []
        for p in self.packs:
            if p.role is PackRole.DISCHARGING:
                current = -discharge_current_a
            elif p.role is PackRole.CHARGING:
                full = p.state.total_charge_as >= p.battery.capacity_as
                current = 0.0 if full else min(charge_current_a, p.battery.max_charge_current_a)
            else:
                current = 0.0
            out.append(replace(p, state=advance(p.battery, p.state, current, duration_s)))
        return PackBank(tuple(out))

    def time_to_empty_s(self, discharge_current_a: float, reserve_as: float = 0.0) -> float:
        """Time until the discharging pack's available well reaches the reserve."""
        d = self.index_of(PackRole.DISCHARGING)
        if d is None:
            return math.inf
        p = self.packs[d]
        return time_to_empty_s(p.battery, p.state, -discharge_current_a, reserve_as=reserve_as)
