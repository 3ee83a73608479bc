"""`plan_mission`: a mission priced from the ground, as one record (:class:`MissionPlan`)."""

from __future__ import annotations

from dataclasses import dataclass

from uav_energy.missions.mission import Mission
from uav_energy.model.load import CurrentMode
from uav_energy.model.params import VehicleParams
from uav_energy.planner.no_return import RoutePoint, point_of_no_return, scan
from uav_energy.planner.pricing import (
    MAX_PACKS,
    Leg,
    TracePoint,
    Vec3,
    batteries_required,
    margin_s,
    price_legs,
    reserve_as,
)
from uav_energy.planner.wind import Wind


@dataclass(frozen=True)
class MissionPlan:
    """The totals, the legs, and the point of no return of a mission on some packs."""

    mission: Mission
    packs: int
    reserve_as: float
    capacity_as: float
    """All packs' capacities B, summed."""
    external_force_n: Vec3
    wind: Wind | None
    legs: tuple[Leg, ...]
    total_time_s: float
    total_energy_j: float
    total_charge_as: float
    feasible: bool
    """The mission is flown to its end with the reserve kept."""
    margin_s: float
    """Hover time left at the end with the reserve (negative: short by; inf: never ends)."""
    batteries_required: int | None
    """The fewest packs (1 .. ``max_packs``) that make it feasible; None: more than that."""
    max_packs: int
    point_of_no_return: RoutePoint | None
    """None: home is within reach from every point of the route."""
    empty_time_s: float | None
    """When the packs run dry flying the mission (no reserve kept); None: they do not."""
    route_points: tuple[RoutePoint, ...]
    trace: tuple[TracePoint, ...]
    """The packs flown to empty, segment by segment."""


def plan_mission(
    mission: Mission,
    vehicle: VehicleParams,
    *,
    packs: int | None = None,
    reserve_fraction: float | None = None,
    wind: Wind | None = None,
    current_mode: CurrentMode = "paper",
    max_packs: int = MAX_PACKS,
) -> MissionPlan:
    """Price ``mission`` on ``packs`` full packs (the profile's count by default) keeping
    ``reserve_fraction`` of a pack's drawable charge (0.10 by default), in ``wind`` (the
    mission's wind when None). Raises InfeasibleError for a leg the vehicle cannot fly."""
    n = vehicle.pack_count if packs is None else packs
    reserve = reserve_as(vehicle, reserve_fraction)
    legs = price_legs(
        mission, vehicle, packs=n, reserve=reserve, wind=wind, current_mode=current_mode
    )
    points = scan(legs)
    force = legs.priced.force_n
    return MissionPlan(
        mission=mission,
        packs=n,
        reserve_as=reserve,
        capacity_as=n * vehicle.battery.capacity_as,
        external_force_n=(float(force[0]), float(force[1]), float(force[2])),
        wind=wind,
        legs=legs.legs,
        total_time_s=legs.total.time_s,
        total_energy_j=legs.total.energy_j,
        total_charge_as=legs.total.charge_as,
        feasible=legs.end.failed_at_s is None,
        margin_s=margin_s(legs),
        batteries_required=batteries_required(legs, max_packs),
        max_packs=max_packs,
        point_of_no_return=point_of_no_return(legs, points),
        empty_time_s=legs.empty.failed_at_s,
        route_points=tuple(points),
        trace=legs.trace,
    )
