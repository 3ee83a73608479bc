"""Pricing what is left to fly: the rest of the mission, or the way home, with the model.

Every leg is planned from rest at its start: the legs between the route's own points with
``motion.plan_leg`` (all at once, vectorised, once per route), the current leg from where the
vehicle is (and the one after it) in plain floats each time the route is re-priced. The
six-stage model has no in-flight entry; the error is the unspent braking of one leg.
Battery currents per stage and while hovering come from ``model.load``. In the power balance
they are priced at the nominal voltage and stand for a power: whoever flies them on the packs
draws that power at the flying pack's voltage (:mod:`uav_energy.model.power_balance`, as the
simulator does), and the charge of a route is the charge so drawn.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from uav_energy.model import hover, motion
from uav_energy.model.load import (
    CurrentMode,
    discharge_current_a,
    hover_battery_current_a,
    stage_battery_currents_a,
)
from uav_energy.model.motor import MotorCoefficients, rotor_power_w, steady_power_w
from uav_energy.model.params import VehicleParams

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Cost:
    time_s: float
    energy_j: float
    charge_as: float
    segments: tuple[tuple[float, float], ...]
    """(battery discharge current A, duration s), in flight order (the power balance's at
    the nominal voltage: :class:`~uav_energy.model.power_balance.Balance`)."""
    end_hover_current_a: float


@dataclass(frozen=True)
class _Fixed:
    """What pricing a route needs that does not depend on where the vehicle is: the hover
    power and currents, the stage currents, and legs 2.. between the route's own points
    (legs 0 and 1 start at or near the vehicle: the first from it, the second from a first
    point that is the vehicle's position while it hovers there)."""

    p_hover_motors: float
    stage_current_a: tuple[float, ...]
    """Battery current in each of the five stages of a leg."""
    stage_power_w: tuple[float, ...]
    """The four motors' power in each of the five stages (plan_leg's stage_power_w)."""
    hold_current_a: tuple[float, ...]
    """Battery current while holding at each point."""
    hold_comm_w: tuple[float, ...]
    tail_segments: tuple[tuple[float, float], ...]
    """Legs 2.. with their holds, in flight order."""
    tail_leg_time_s: float
    tail_energy_j: float
    tail_charge_as: float
    tail_durations_s: tuple[tuple[float, ...], ...] = ()
    """Legs 2..'s five stage durations (for a :class:`StageCurrents` hook)."""


class StageCurrents(Protocol):
    """A per-phase scaling hook of :func:`price_routes`: the battery current of each stage
    of a leg and of a hold, given the model's (the current-only rung prices with the
    currents learnt per phase, :mod:`.phase_currents`)."""

    def leg_currents_a(
        self,
        start_m: Vec3,
        end_m: Vec3,
        durations_s: Sequence[float],
        model_a: Sequence[float],
    ) -> list[float]: ...

    def hold_current_a(self, model_a: float) -> float: ...


class FixedPartCache:
    """The fixed parts of the last few routes priced (first in, first out): a monitor
    re-prices the same mission once a second, and only its legs from the vehicle change.
    One per monitor (its :class:`~uav_energy.estimator.forecast.Forecaster`); not shared
    between threads."""

    def __init__(self, size: int = 16) -> None:
        self.size = size
        self._parts: dict[tuple[object, ...], _Fixed] = {}

    def get(self, key: tuple[object, ...]) -> _Fixed | None:
        return self._parts.get(key)

    def put(self, key: tuple[object, ...], fixed: _Fixed) -> None:
        if len(self._parts) >= self.size:
            self._parts.pop(next(iter(self._parts)))  # the oldest
        self._parts[key] = fixed

    def __len__(self) -> int:
        return len(self._parts)


def _fixed_part(
    vehicle: VehicleParams,
    coeffs: MotorCoefficients,
    mode: CurrentMode,
    points_m: np.ndarray,
    holds_s: np.ndarray,
    comm: np.ndarray,
    travel_comm_w: float,
    external_force_n: np.ndarray,
    v: float,
    cache: FixedPartCache | None,
) -> _Fixed:
    key = (
        vehicle,
        coeffs,
        mode,
        points_m.shape,
        points_m.tobytes(),
        holds_s.tobytes(),
        comm.tobytes(),
        travel_comm_w,
        external_force_n.tobytes(),
        v,
    )
    fixed = None if cache is None else cache.get(key)
    if fixed is not None:
        return fixed
    af = vehicle.airframe
    v_h = float(hover.hover_rotor_speed_rad_s(af, external_force_n))
    p_hover_motors = 4.0 * float(rotor_power_w(vehicle.motor, v_h))
    stage_i = np.asarray(stage_battery_currents_a(vehicle, v, mode, travel_comm_w), dtype=float)
    # one call for every hold: the hover current is affine in the comm power
    hover_i = np.asarray(
        discharge_current_a(vehicle, np.full((len(comm), 4), v_h), 0.0, comm, mode), dtype=float
    ).reshape(len(comm))
    tail_segments: tuple[tuple[float, float], ...] = ()
    tail_leg_time = tail_energy = tail_charge = 0.0
    tail_durations: tuple[tuple[float, ...], ...] = ()
    if len(points_m) > 2:
        plan = motion.plan_leg(
            af, coeffs, points_m[1:-1], points_m[2:], external_force_n, rotor_speed_rad_s=v
        )
        durations = np.asarray(plan.stage_durations_s).reshape(len(points_m) - 2, 5)
        tail_segments = _segments(
            durations.tolist(), holds_s[2:].tolist(), hover_i[2:].tolist(), stage_i.tolist()
        )
        tail_leg_time = float(durations.sum())
        tail_energy = float(np.sum(plan.stage_energies_j)) + travel_comm_w * tail_leg_time
        tail_charge = float(np.sum(durations @ stage_i))
        tail_durations = tuple(tuple(row) for row in durations.tolist())
    p_att = float(motion.attitude_stage_power_w(coeffs, v))
    p_full = 4.0 * float(steady_power_w(coeffs, v))
    fixed = _Fixed(
        p_hover_motors,
        tuple(stage_i.tolist()),
        (p_att, p_full, p_att, p_full, p_att),
        tuple(hover_i.tolist()),
        tuple(comm.tolist()),
        tail_segments,
        tail_leg_time,
        tail_energy,
        tail_charge,
        tail_durations,
    )
    if cache is not None:
        cache.put(key, fixed)
    return fixed


def _segments(
    durations: Sequence[Sequence[float]],
    holds: Sequence[float],
    hover_i: Sequence[float],
    stage_i: Sequence[float],
) -> tuple[tuple[float, float], ...]:
    """(current, duration) of each leg's stages then its hold, skipping empty ones (plain
    floats in, one leg's five stage durations per row)."""
    segments: list[tuple[float, float]] = []
    for leg, hold, i_hold in zip(durations, holds, hover_i, strict=False):
        for i_stage, d in zip(stage_i, leg, strict=True):
            if d > 0:
                segments.append((i_stage, d))
        if hold > 0:
            segments.append((i_hold, hold))
    return tuple(segments)


@dataclass(frozen=True)
class RouteSpec:
    """A route to price from the vehicle's position: :func:`price_route`'s arguments."""

    points_m: np.ndarray
    holds_s: np.ndarray
    hold_comm_w: np.ndarray
    travel_comm_w: float
    rotor_speed_rad_s: float | None = None
    first_hold_s: float | None = None


def return_spec(target_m: Vec3, travel_comm_w: float) -> RouteSpec:
    """The way home (or to the DLC source) as a route: one leg to ``target_m``, no hold, the
    travel comm load: what the monitor's safe-return check and the planner's point of no
    return both price."""
    return RouteSpec(np.array([target_m], dtype=float), np.zeros(1), np.zeros(1), travel_comm_w)


def price_route(
    vehicle: VehicleParams,
    coeffs: MotorCoefficients,
    mode: CurrentMode,
    start_m: Vec3,
    points_m: np.ndarray,
    holds_s: np.ndarray,
    hold_comm_w: np.ndarray,
    travel_comm_w: float,
    external_force_n: np.ndarray,
    rotor_speed_rad_s: float | None = None,
    first_hold_s: float | None = None,
) -> Cost:
    """Fly from ``start_m`` through ``points_m`` (N x 3, ENU), hovering ``holds_s`` at each.

    ``first_hold_s`` replaces the first hold (the vehicle is already hovering at the first
    point: ``points_m[0] == start_m``). Raises InfeasibleError for a leg the UAV cannot fly.
    The part of the price that does not depend on ``start_m`` and the first point (legs
    2.., the currents) is computed once per route and reused while the vehicle flies it.
    """
    spec = RouteSpec(points_m, holds_s, hold_comm_w, travel_comm_w, rotor_speed_rad_s, first_hold_s)
    return price_routes(vehicle, coeffs, mode, start_m, external_force_n, [spec])[0]


def price_routes(
    vehicle: VehicleParams,
    coeffs: MotorCoefficients,
    mode: CurrentMode,
    start_m: Vec3,
    external_force_n: np.ndarray,
    routes: list[RouteSpec],
    *,
    cache: FixedPartCache | None = None,
    stage_currents: StageCurrents | None = None,
) -> list[Cost]:
    """:func:`price_route` for several routes from the same start (the rest of the mission
    and the way home). Their legs from the vehicle (one or two per route, re-planned every
    time the vehicle has moved) are planned in plain floats
    (:func:`motion.leg_stage_durations_floats`); the rest of each route comes from its
    fixed part (kept in ``cache`` when one is given). ``stage_currents`` replaces the model's
    battery currents stage by stage (:func:`_restaged`); the legs and their times are the
    same."""
    af = vehicle.airframe
    force = np.asarray(external_force_n, dtype=float)
    force_f = (float(force[0]), float(force[1]), float(force[2]))
    start = (float(start_m[0]), float(start_m[1]), float(start_m[2]))
    out = []
    for r in routes:
        v = float(af.max_rotor_speed_rad_s if r.rotor_speed_rad_s is None else r.rotor_speed_rad_s)
        points = np.asarray(r.points_m, dtype=float)
        holds = np.asarray(r.holds_s, dtype=float)
        comm = np.asarray(r.hold_comm_w, dtype=float)
        if len(points) == 0:
            v_h = float(hover.hover_rotor_speed_rad_s(af, force))
            i_hover = hover_battery_current_a(vehicle, v_h, mode, 0.0)
            if stage_currents is not None:
                i_hover = stage_currents.hold_current_a(i_hover)
            out.append(Cost(0.0, 0.0, 0.0, (), i_hover))
            continue
        fixed = _fixed_part(
            vehicle, coeffs, mode, points, holds, comm, r.travel_comm_w, force, v, cache
        )
        hold_list = holds.tolist()
        if r.first_hold_s is not None:
            hold_list[0] = float(r.first_hold_s)
        # legs 0 and 1: from the vehicle, and from the first point
        head_points = [tuple(x) for x in points[:2].tolist()]
        legs = [
            motion.leg_stage_durations_floats(af, a, b, force_f, v)
            for a, b in zip([start, *head_points[:-1]], head_points, strict=True)
        ]
        segments = _segments(legs, hold_list, fixed.hold_current_a, fixed.stage_current_a)
        head_time = head_energy = head_charge = 0.0
        for leg in legs:
            for i_stage, p_stage, d in zip(
                fixed.stage_current_a, fixed.stage_power_w, leg, strict=True
            ):
                head_time += d
                head_energy += d * p_stage
                head_charge += d * i_stage
        holds_total = sum(hold_list)
        energy = (
            head_energy
            + r.travel_comm_w * head_time
            + fixed.tail_energy_j
            + sum(
                h * (fixed.p_hover_motors + c)
                for h, c in zip(hold_list, fixed.hold_comm_w, strict=True)
            )
        )
        charge = (
            head_charge
            + fixed.tail_charge_as
            + sum(h * i for h, i in zip(hold_list, fixed.hold_current_a, strict=True))
        )
        time_s = head_time + fixed.tail_leg_time_s + holds_total
        # the avionics draw all along (in the currents already; their power here)
        energy += vehicle.avionics.current_a * vehicle.battery.nominal_voltage_v * time_s
        cost = Cost(
            time_s, energy, charge, segments + fixed.tail_segments, fixed.hold_current_a[-1]
        )
        if stage_currents is not None:
            starts = [start, *head_points[:-1], *(tuple(x) for x in points[1:-1].tolist())]
            ends = [*head_points, *(tuple(x) for x in points[2:].tolist())]
            cost = _restaged(
                cost,
                stage_currents,
                fixed,
                starts,
                ends,
                [*legs, *fixed.tail_durations_s],
                hold_list,
            )
        out.append(cost)
    return out


def _restaged(
    cost: Cost,
    hook: StageCurrents,
    fixed: _Fixed,
    starts: Sequence[Sequence[float]],
    ends: Sequence[Sequence[float]],
    durations: Sequence[Sequence[float]],
    holds: Sequence[float],
) -> Cost:
    """``cost`` with each leg's stage currents and each hold's current from ``hook``: the
    same segments in the same order (times unchanged), the charge their sum, the energy
    scaled with the charge (the hook knows currents, not powers)."""
    segments: list[tuple[float, float]] = []
    hold_i = [hook.hold_current_a(i) for i in fixed.hold_current_a]
    for a, b, leg, hold, i_hold in zip(starts, ends, durations, holds, hold_i, strict=True):
        start = (float(a[0]), float(a[1]), float(a[2]))
        end = (float(b[0]), float(b[1]), float(b[2]))
        currents = hook.leg_currents_a(start, end, leg, fixed.stage_current_a)
        for i_stage, d in zip(currents, leg, strict=True):
            if d > 0:
                segments.append((i_stage, d))
        if hold > 0:
            segments.append((i_hold, hold))
    charge = sum(i * d for i, d in segments)
    ratio = charge / cost.charge_as if cost.charge_as > 0 else 1.0
    return Cost(cost.time_s, cost.energy_j * ratio, charge, tuple(segments), hold_i[-1])
