"""A mission priced from the ground, with the monitor's own pricer.

The route is what the monitor's :class:`~uav_energy.estimator.route.RouteTracker` gives at
take-off (the vehicle hovering at the mission's start, the first waypoint its target), priced
with :func:`~uav_energy.estimator.mission_cost.price_routes` exactly as the monitor prices
the rest of a mission, and flown on the packs with
:func:`~uav_energy.model.pack.run_profile_flight` (KiBaM, hand-over). Each leg is priced on
its own from rest at its start, as the route pricing plans every leg: the legs' sums are the
route's totals.

Two things the monitor does not know in flight, the planner uses:

- the DLC harvest where each leg is flown (the monitor takes its harvest at the vehicle's
  position now for the whole rest): a leg's travel at the mean harvest along it (Simpson's
  rule over its start, middle and end), its hold at the harvest at the waypoint;
- the packs' state along the route, from which :mod:`.no_return` prices the way home.

Pack count and reserve as the monitor's: ``PackBank.full(battery, n, charging=n > 1)``
and the reserve as a fraction of one pack's drawable charge omega B (default 0.10). More
packs do not make the vehicle heavier here: the airframe's mass is the profile's.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from uav_energy.errors import InputError
from uav_energy.estimator.mission_cost import Cost, RouteSpec, price_routes
from uav_energy.estimator.reserve import Reserve
from uav_energy.estimator.route import RouteTracker
from uav_energy.missions.mission import Mission
from uav_energy.model import dlc, hover
from uav_energy.model.load import CurrentMode, charge_current_a
from uav_energy.model.motor import MotorCoefficients, coefficients
from uav_energy.model.pack import PackBank, flight_time_s
from uav_energy.model.params import VehicleParams
from uav_energy.model.power_balance import Balance, balance_of, flight_time_at_power_s
from uav_energy.planner.leg_detail import (
    DlcAt,
    discharging_pack,
    dlc_at,
    hold_spec,
    pack_states_of_charge,
    stage_times_s,
)
from uav_energy.planner.pack_flight import PackState, fly, state_of_charge
from uav_energy.planner.wind import Wind

Vec3 = tuple[float, float, float]
MAX_PACKS = 16
"""``batteries_required`` is searched over 1 .. this many packs (the CLI's --packs range)."""


@dataclass(frozen=True)
class Leg:
    """From the previous point (the start for leg 0) to waypoint ``index``, then its hold."""

    index: int
    seq: int
    start_m: Vec3
    end_m: Vec3
    distance_m: float
    travel_time_s: float
    hold_s: float
    time_s: float
    energy_j: float
    charge_as: float
    end_time_s: float
    """Since the start, after the hold."""
    travel_charge_a: float
    """The DLC charge current while travelling (0 without a source)."""
    state_of_charge_end: float
    """The packs flown to empty (no reserve kept), after the hold."""
    cost: Cost
    stage_times_s: tuple[float, ...]
    """The six stages (:data:`~.leg_detail.STAGE_NAMES`): 1..5 the travel, 6 the hold."""
    travel_energy_j: float
    travel_charge_as: float
    hold_energy_j: float
    """The hold (stage 6, hovering at the waypoint) priced on its own."""
    hold_charge_as: float
    hold_charge_a: float
    """The DLC charge current while holding (the harvest at the waypoint; 0 without a source)."""
    dlc: DlcAt | None
    """The laser at the waypoint; None: the mission has no DLC source."""
    pack_state_of_charge_end: tuple[float, ...]
    """Each pack's state of charge after the hold, flown to empty (no reserve kept)."""
    discharging_pack_end: int | None
    """The pack flown on after the hold (0-based); None: none left."""

    @property
    def dlc_charge_as(self) -> float | None:
        """The charge the laser puts in over the leg (travel and hold); None without a source."""
        if self.dlc is None:
            return None
        return self.travel_charge_a * self.travel_time_s + self.hold_charge_a * self.hold_s


class TracePoint(NamedTuple):
    """The packs at a segment's end, flown to empty (no reserve kept)."""

    time_s: float
    state_of_charge: float
    available_as: tuple[float, ...]
    """Each pack's available well y1."""


def trace_point(state: PackState) -> TracePoint:
    y1 = tuple(p.state.available_charge_as for p in state.bank.packs)
    return TracePoint(state.time_s, state_of_charge(state.bank), y1)


class Priced(NamedTuple):
    """What pricing needs besides the mission: the vehicle and how to price."""

    vehicle: VehicleParams
    coeffs: MotorCoefficients
    mode: CurrentMode
    force_n: np.ndarray
    mission: Mission

    @property
    def balance(self) -> Balance | None:
        """How the priced currents are drawn (None: as priced, the paper's accounting)."""
        return balance_of(self.vehicle, self.mode)

    def price(self, start_m: Vec3, specs: list[RouteSpec]) -> list[Cost]:
        return price_routes(self.vehicle, self.coeffs, self.mode, start_m, self.force_n, specs)

    def harvest_a(self, position_m: Sequence[float]) -> float:
        """The DLC charge current at ``position_m`` (eqs. DLC, DLC2; 0 without a source)."""
        m, v = self.mission, self.vehicle
        if m.dlc_source_m is None:
            return 0.0
        h = dlc.harvest_at(
            v.dlc, position_m, m.dlc_source_m, v.battery.max_charge_power_w, m.dlc_source_power_w
        )
        return float(charge_current_a(v, h.harvested_power_w))

    def travel_harvest_a(self, a: Sequence[float], b: Sequence[float]) -> float:
        """The mean charge current along a -> b (Simpson's rule)."""
        if self.mission.dlc_source_m is None:
            return 0.0
        mid = [(x + y) / 2.0 for x, y in zip(a, b, strict=True)]
        return (self.harvest_a(a) + 4.0 * self.harvest_a(mid) + self.harvest_a(b)) / 6.0


def external_force_n(vehicle: VehicleParams, mission: Mission, wind: Wind | None) -> np.ndarray:
    """F_e as the monitor takes it from a mission (its F_e verbatim, else gravity + its wind
    force), with ``wind`` replacing the mission's wind."""
    if mission.external_force_n is not None:
        if wind is not None:
            raise InputError(
                f"--wind: mission '{mission.name}' gives its external force verbatim "
                "(external_force_n, gravity included); a wind cannot be added to it",
                hint="use a mission with wind_force_n, or none",
            )
        return np.asarray(mission.external_force_n, dtype=float)
    wind_n = mission.wind_force_n if wind is None else wind.force_n(vehicle.airframe)
    return np.asarray(hover.external_force_n(vehicle.airframe, wind_n), dtype=float)


def take_off_route(mission: Mission) -> RouteSpec:
    """The rest of the mission as the monitor sees it at take-off (its route tracker, the
    vehicle hovering at the start, the first waypoint its target)."""
    route = RouteTracker(mission).remaining(mission.start_m)
    assert route is not None  # a Mission has at least one waypoint and a start
    return route.spec()


def leg_spec(route: RouteSpec, i: int) -> RouteSpec:
    """Leg ``i`` of ``route`` as a route of its own (to waypoint i and its hold)."""
    return RouteSpec(
        route.points_m[i : i + 1],
        route.holds_s[i : i + 1],
        route.hold_comm_w[i : i + 1],
        route.travel_comm_w,
        route.rotor_speed_rad_s,
    )


def split_hold(
    cost: Cost, hold_s: float
) -> tuple[list[tuple[float, float]], list[tuple[float, float]]]:
    """A one-leg cost's segments as (travel, hold): the hold is the last segment."""
    segs = list(cost.segments)
    if hold_s > 0 and segs:
        return segs[:-1], segs[-1:]
    return segs, []


@dataclass(frozen=True)
class PricedRoute:
    """The legs priced, and the packs flown along them (to the reserve, and to empty)."""

    priced: Priced
    route: RouteSpec
    total: Cost
    legs: tuple[Leg, ...]
    leg_starts: tuple[PackState, ...]
    """The packs (with the reserve) at the start of each leg."""
    end: PackState
    empty: PackState
    """The packs flown to empty (no reserve): when they ran dry, if they did."""
    trace: tuple[TracePoint, ...]
    """The packs flown to empty, at the start and at every segment's end."""
    reserve_as: float


def reserve_as(vehicle: VehicleParams, reserve_fraction: float | None) -> float:
    """The monitor's reserve (:class:`~uav_energy.estimator.reserve.Reserve`) without a
    vehicle's parameters: the fraction of one pack's drawable charge, 0.10 by default."""
    b = vehicle.battery
    return Reserve(reserve_fraction).reserve_as(b.splitting_factor, b.capacity_as)


def full_bank(vehicle: VehicleParams, packs: int) -> PackBank:
    return PackBank.full(vehicle.battery, packs, charging=packs > 1)


def price_legs(
    mission: Mission,
    vehicle: VehicleParams,
    *,
    packs: int,
    reserve: float,
    wind: Wind | None = None,
    current_mode: CurrentMode = "paper",
    bank: PackBank | None = None,
) -> PricedRoute:
    """Every leg priced and flown on ``packs`` full packs keeping ``reserve`` A s (on
    ``bank`` instead when given: the packs as they are in flight, for the dashboard's
    point of no return from where the vehicle is)."""
    priced = Priced(
        vehicle,
        coefficients(vehicle.motor),
        current_mode,
        external_force_n(vehicle, mission, wind),
        mission,
    )
    route = take_off_route(mission)
    total = priced.price(mission.start_m, [route])[0]
    bank = full_bank(vehicle, packs) if bank is None else bank
    with_reserve = PackState(bank, 0.0)
    to_empty = PackState(bank, 0.0)
    trace = [trace_point(to_empty)]
    legs: list[Leg] = []
    starts: list[PackState] = []
    a: Vec3 = mission.start_m
    for i, wp in enumerate(mission.waypoints):
        b = wp.position_m
        cost = priced.price(a, [leg_spec(route, i)])[0]
        hold = float(route.holds_s[i])
        travel, holding = split_hold(cost, hold)
        i_travel, i_hold = priced.travel_harvest_a(a, b), priced.harvest_a(b)
        starts.append(with_reserve)
        balance = priced.balance
        with_reserve = fly(with_reserve, travel, i_travel, reserve, balance)
        with_reserve = fly(with_reserve, holding, i_hold, reserve, balance)
        leg_start_as = to_empty.charge_as
        for seg in travel:
            to_empty = fly(to_empty, [seg], i_travel, 0.0, balance)
            trace.append(trace_point(to_empty))
        travel_as = to_empty.charge_as - leg_start_as
        for seg in holding:
            to_empty = fly(to_empty, [seg], i_hold, 0.0, balance)
            trace.append(trace_point(to_empty))
        travel_time = float(sum(d for _, d in travel))
        held = priced.price(b, [hold_spec(route, i, b)])[0] if hold > 0 else None
        hold_energy = 0.0 if held is None else held.energy_j
        hold_charge = 0.0 if held is None else held.charge_as
        if balance is not None:  # the charge as flown, at the packs' voltages
            hold_charge = to_empty.charge_as - leg_start_as - travel_as
            cost = replace(cost, charge_as=to_empty.charge_as - leg_start_as)
        legs.append(
            Leg(
                index=i,
                seq=wp.seq,
                start_m=a,
                end_m=b,
                distance_m=math.dist(a, b),
                travel_time_s=travel_time,
                hold_s=hold,
                time_s=cost.time_s,
                energy_j=cost.energy_j,
                charge_as=cost.charge_as,
                end_time_s=with_reserve.time_s,
                travel_charge_a=i_travel,
                state_of_charge_end=state_of_charge(to_empty.bank),
                cost=cost,
                stage_times_s=stage_times_s(
                    vehicle, priced.coeffs, priced.force_n, route, a, b, hold
                ),
                travel_energy_j=cost.energy_j - hold_energy,
                travel_charge_as=cost.charge_as - hold_charge,
                hold_energy_j=hold_energy,
                hold_charge_as=hold_charge,
                hold_charge_a=i_hold,
                dlc=dlc_at(vehicle, mission, b),
                pack_state_of_charge_end=pack_states_of_charge(to_empty.bank),
                discharging_pack_end=discharging_pack(to_empty.bank),
            )
        )
        a = b
    if priced.balance is not None:
        total = replace(total, charge_as=to_empty.charge_as)
    return PricedRoute(
        priced,
        route,
        total,
        tuple(legs),
        tuple(starts),
        with_reserve,
        to_empty,
        tuple(trace),
        reserve,
    )


def margin_s(plan: PricedRoute) -> float:
    """Hover time left at the end with the reserve kept (as the monitor's mission margin);
    negative: how much sooner than the end the last pack reaches the reserve; inf when the
    harvest outlasts the hover."""
    end = plan.end
    if end.failed_at_s is not None:
        return end.failed_at_s - end.time_s
    last = plan.legs[-1].end_m
    i_hover, harvest = plan.total.end_hover_current_a, plan.priced.harvest_a(last)
    balance = plan.priced.balance
    if balance is not None:
        return flight_time_at_power_s(end.bank, i_hover, balance, harvest, plan.reserve_as)
    return flight_time_s(end.bank, i_hover, harvest, plan.reserve_as)


def feasible_with(plan: PricedRoute, packs: int) -> bool:
    """Whether the mission is flown to its end on ``packs`` full packs with the reserve."""
    state = PackState(full_bank(plan.priced.vehicle, packs), 0.0)
    for leg in plan.legs:
        travel, holding = split_hold(leg.cost, leg.hold_s)
        balance = plan.priced.balance
        state = fly(state, travel, leg.travel_charge_a, plan.reserve_as, balance)
        state = fly(state, holding, plan.priced.harvest_a(leg.end_m), plan.reserve_as, balance)
        if state.failed_at_s is not None:
            return False
    return True


def batteries_required(plan: PricedRoute, max_packs: int = MAX_PACKS) -> int | None:
    """The fewest full packs (1 .. ``max_packs``) that fly the mission with the reserve;
    None if even ``max_packs`` do not."""
    for n in range(1, max_packs + 1):
        if feasible_with(plan, n):
            return n
    return None
