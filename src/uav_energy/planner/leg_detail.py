"""What a leg is made of, from the model: the six stages' times (``motion.plan_leg``), the
hold priced on its own (the monitor's pricer, a route of no length), the DLC harvest at the
waypoint (``dlc.harvest_at``, as the monitor computes its DLC fields) and each pack's state
of charge.

A leg is stages 1..5 of the paper's six-stage model (attitude change, full acceleration,
attitude change, full braking, attitude change) and stage 6, the hover at the waypoint
(its hold: a waypoint's param1 or a loiter's time).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uav_energy.estimator.mission_cost import RouteSpec
from uav_energy.missions.mission import Mission
from uav_energy.model import dlc, motion
from uav_energy.model.motor import MotorCoefficients
from uav_energy.model.pack import PackBank, PackRole
from uav_energy.model.params import VehicleParams

Vec3 = tuple[float, float, float]

STAGE_NAMES = (
    "attitude to accelerate",
    "accelerate",
    "attitude to brake",
    "brake",
    "attitude to hover",
    "hover (hold)",
)
"""The six stages of a leg (paper Section III, ``model.motion``), in flight order."""

NO_DLC = (
    "the mission configures no DLC source (dlc.source_m in a TOML mission; a .plan, "
    ".waypoints or log mission has none): give a TOML mission with [dlc]"
)


@dataclass(frozen=True)
class DlcAt:
    """The laser at a waypoint (``dlc.harvest_at``): the distance to the source, the source
    power (given, or the eq. DLC2 bound there) and the harvested power P0."""

    distance_m: float
    source_power_w: float
    harvested_power_w: float


def stage_times_s(
    vehicle: VehicleParams,
    coeffs: MotorCoefficients,
    force_n: np.ndarray,
    route: RouteSpec,
    a: Vec3,
    b: Vec3,
    hold_s: float,
) -> tuple[float, ...]:
    """The six stages' durations of the leg a -> b against F_e ``force_n``: stages 1..5
    from ``motion.plan_leg`` (the pricer plans the same stages with
    ``leg_stage_durations_floats``; a test holds them together), stage 6 the hold."""
    af = vehicle.airframe
    v = af.max_rotor_speed_rad_s if route.rotor_speed_rad_s is None else route.rotor_speed_rad_s
    plan = motion.plan_leg(af, coeffs, np.asarray(a), np.asarray(b), force_n, rotor_speed_rad_s=v)
    stages = [float(x) for x in np.asarray(plan.stage_durations_s).reshape(5)]
    return (*stages, float(hold_s))


def hold_spec(route: RouteSpec, i: int, at_m: Vec3) -> RouteSpec:
    """The hold of waypoint ``i`` as a route of no length (priced from ``at_m``, the point)."""
    return RouteSpec(
        np.array([at_m], dtype=float),
        route.holds_s[i : i + 1],
        route.hold_comm_w[i : i + 1],
        route.travel_comm_w,
        route.rotor_speed_rad_s,
    )


def dlc_at(vehicle: VehicleParams, mission: Mission, position_m: Sequence[float]) -> DlcAt | None:
    """The DLC harvest at ``position_m`` (eqs. DLC, DLC2); None without a source."""
    m, v = mission, vehicle
    if m.dlc_source_m is None:
        return None
    h = dlc.harvest_at(
        v.dlc, position_m, m.dlc_source_m, v.battery.max_charge_power_w, m.dlc_source_power_w
    )
    return DlcAt(h.distance_m, h.source_power_w, h.harvested_power_w)


def pack_states_of_charge(bank: PackBank) -> tuple[float, ...]:
    """Each pack's charge (available + bound) over its capacity."""
    return tuple(
        (p.state.available_charge_as + p.state.bound_charge_as) / p.battery.capacity_as
        for p in bank.packs
    )


def discharging_pack(bank: PackBank) -> int | None:
    """The pack the vehicle flies on (0-based); None when none is left."""
    return bank.index_of(PackRole.DISCHARGING)
