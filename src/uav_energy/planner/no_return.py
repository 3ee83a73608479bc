"""The point of no return: the last point along the route from which the vehicle can still
fly home with the reserve.

A point of leg i is named by its progress s in [0, 2]: s in [0, 1] the fraction of the leg
flown (a point in flight is priced as the monitor prices it: the leg so far from rest to a
stop there), s in (1, 2] the fraction of the hold spent at the waypoint. At a point, the
packs are those flown there (with the reserve, :func:`~.pricing.fly`), and the way home is
the monitor's safe-return route (:func:`~uav_energy.estimator.mission_cost.return_spec`:
one leg to home on the ground) priced with the same pricer and flown on those packs.

The route is scanned at s = 0.25, 0.5, 0.75, 1 (arrival) and 2 (after the hold) of every
leg; between the last point that can return and the first that cannot, s is bisected
(:data:`BISECTIONS` times). Points after the first that cannot return are not considered:
past it, the vehicle is committed, whether or not it later comes closer to home.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uav_energy.errors import InfeasibleError
from uav_energy.estimator.mission_cost import RouteSpec, return_spec
from uav_energy.model.pack import run_profile_flight
from uav_energy.model.power_balance import run_profile_at_power
from uav_energy.planner.pack_flight import PackState, fly, state_of_charge
from uav_energy.planner.pricing import PricedRoute, Vec3, split_hold

HOME_M: Vec3 = (0.0, 0.0, 0.0)
"""The monitor's return target "home": the origin, on the ground."""
SCAN = (0.25, 0.5, 0.75, 1.0, 2.0)
BISECTIONS = 12
"""A quarter leg bisected 12 times: 1/16384 of a leg (6 mm of a 100 m leg)."""


@dataclass(frozen=True)
class RoutePoint:
    """A point along the route, the packs there, and the way home from it."""

    leg: int
    progress: float
    """s: 0..1 the leg flown, 1..2 its hold spent."""
    position_m: Vec3
    distance_m: float
    """Flown from the start."""
    time_s: float
    state_of_charge: float
    """With the reserve kept (as flown to here)."""
    can_return: bool
    return_time_s: float | None
    return_charge_as: float | None


def point_at(plan: PricedRoute, leg: int, s: float) -> tuple[Vec3, float, PackState]:
    """Where the vehicle is at progress ``s`` of ``leg``, the distance flown, the packs."""
    this = plan.legs[leg]
    start = plan.leg_starts[leg]
    before = sum(x.distance_m for x in plan.legs[:leg])
    pr = plan.priced
    if s <= 0.0:
        return this.start_m, before, start
    f = min(s, 1.0)
    a, b = this.start_m, this.end_m
    p: Vec3 = (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2]))
    if f == 1.0:
        travel, holding = split_hold(this.cost, this.hold_s)
        p = b
    else:
        r = plan.route
        spec = RouteSpec(
            np.array([p]), np.zeros(1), np.zeros(1), r.travel_comm_w, r.rotor_speed_rad_s
        )
        travel, holding = list(pr.price(a, [spec])[0].segments), []
    state = fly(start, travel, pr.travel_harvest_a(a, p), plan.reserve_as, pr.balance)
    if s > 1.0 and holding:
        ((i_hold, hold),) = holding
        hold_part = [(i_hold, (s - 1.0) * hold)]
        state = fly(state, hold_part, pr.harvest_a(b), plan.reserve_as, pr.balance)
    return p, before + f * this.distance_m, state


def evaluate(plan: PricedRoute, leg: int, s: float) -> RoutePoint:
    """The point at progress ``s`` of ``leg`` and whether the vehicle can return from it."""
    p, dist, state = point_at(plan, leg, s)
    can, t_ret, q_ret = False, None, None
    if state.failed_at_s is None:
        pr = plan.priced
        try:
            ret = pr.price(p, [return_spec(HOME_M, plan.route.travel_comm_w)])[0]
        except InfeasibleError:
            ret = None  # the way home cannot be flown (a wind too strong for that leg)
        if ret is not None:
            t_ret, q_ret = ret.time_s, ret.charge_as
            harvest = pr.travel_harvest_a(p, HOME_M)
            if pr.balance is not None:  # drawn at the packs' voltages on the way home
                flown = run_profile_at_power(
                    state.bank, ret.segments, pr.balance, harvest, plan.reserve_as
                )
                t_fail, q_ret = flown.failed_at_s, flown.charge_as
            else:
                t_fail, _ = run_profile_flight(
                    state.bank, list(ret.segments), harvest, plan.reserve_as
                )
            can = t_fail is None
    return RoutePoint(leg, s, p, dist, state.time_s, state_of_charge(state.bank), can, t_ret, q_ret)


def scan(plan: PricedRoute) -> list[RoutePoint]:
    """The start and the scan points of every leg, in flight order (hold points only where
    the waypoint has a hold)."""
    points = [evaluate(plan, 0, 0.0)]
    for i, leg in enumerate(plan.legs):
        for s in SCAN:
            if s > 1.0 and leg.hold_s <= 0.0:
                continue
            points.append(evaluate(plan, i, s))
    return points


def point_of_no_return(plan: PricedRoute, points: list[RoutePoint]) -> RoutePoint | None:
    """The last point before the first one that cannot return, refined by bisection; None
    when the vehicle can return home from every point of the route. If it cannot return
    even from the start, the start."""
    first_bad = next((k for k, q in enumerate(points) if not q.can_return), None)
    if first_bad is None:
        return None
    if first_bad == 0:
        return points[0]
    ok, bad = points[first_bad - 1], points[first_bad]
    lo = ok.progress if ok.leg == bad.leg else 0.0
    hi = bad.progress
    best = ok if ok.leg == bad.leg else evaluate(plan, bad.leg, 0.0)
    if not best.can_return:  # the start of the leg (end of the last one) is the answer
        return ok
    for _ in range(BISECTIONS):
        mid = (lo + hi) / 2.0
        q = evaluate(plan, bad.leg, mid)
        if q.can_return:
            lo, best = mid, q
        else:
            hi = mid
    return best
