"""A :class:`~.mission_plan.MissionPlan` as a table for people and as JSON for tools."""

from __future__ import annotations

import math
from typing import Any

from uav_energy.planner.leg_detail import NO_DLC, STAGE_NAMES
from uav_energy.planner.mission_plan import MissionPlan
from uav_energy.planner.no_return import RoutePoint
from uav_energy.planner.pricing import Leg
from uav_energy.planner.wind_sweep import SweepPoint, WindSweep


def _finite(x: float | None) -> float | None:
    return x if x is not None and math.isfinite(x) else None


def _point_dict(plan: MissionPlan, q: RoutePoint) -> dict[str, Any]:
    lat, lon, alt = plan.mission.origin.to_global(*q.position_m)
    leg = plan.legs[q.leg]
    return {
        "leg": q.leg,
        "waypoint_seq": leg.seq,
        "leg_progress": q.progress,
        "distance_m": q.distance_m,
        "time_s": q.time_s,
        "position_m": list(q.position_m),
        "lat_deg": lat,
        "lon_deg": lon,
        "alt_m": alt,
        "state_of_charge": q.state_of_charge,
        "return_time_s": q.return_time_s,
        "return_charge_as": q.return_charge_as,
    }


def plan_dict(plan: MissionPlan) -> dict[str, Any]:
    """The JSON object of ``plan`` (SI, units in the keys; null where there is no value:
    an unbounded margin, no point of no return, packs that never run dry)."""
    w = plan.wind
    pnr = plan.point_of_no_return
    return {
        "mission": plan.mission.name,
        "packs": plan.packs,
        "reserve_as": plan.reserve_as,
        "wind": None
        if w is None
        else {"speed_m_s": w.speed_m_s, "from_deg": w.from_deg, "velocity_m_s": w.velocity_m_s},
        "external_force_n": list(plan.external_force_n),
        "total_time_s": plan.total_time_s,
        "total_energy_j": plan.total_energy_j,
        "total_charge_as": plan.total_charge_as,
        "total_distance_m": sum(leg.distance_m for leg in plan.legs),
        "feasible": plan.feasible,
        "margin_s": _finite(plan.margin_s),
        "batteries_required": plan.batteries_required,
        "batteries_searched": plan.max_packs,
        "point_of_no_return": None if pnr is None else _point_dict(plan, pnr),
        "empty_time_s": plan.empty_time_s,
        "stage_names": list(STAGE_NAMES),
        "legs": [
            {
                "leg": leg.index,
                "waypoint_seq": leg.seq,
                "start_m": list(leg.start_m),
                "end_m": list(leg.end_m),
                "distance_m": leg.distance_m,
                "travel_time_s": leg.travel_time_s,
                "hold_s": leg.hold_s,
                "time_s": leg.time_s,
                "energy_j": leg.energy_j,
                "charge_as": leg.charge_as,
                "end_time_s": leg.end_time_s,
                "stage_times_s": list(leg.stage_times_s),
                "travel_energy_j": leg.travel_energy_j,
                "travel_charge_as": leg.travel_charge_as,
                "hold_energy_j": leg.hold_energy_j,
                "hold_charge_as": leg.hold_charge_as,
                "dlc_charge_current_a": leg.travel_charge_a,
                "dlc_hold_charge_current_a": leg.hold_charge_a,
                "dlc_charge_as": leg.dlc_charge_as,
                "dlc_distance_m": None if leg.dlc is None else leg.dlc.distance_m,
                "dlc_source_power_w": None if leg.dlc is None else leg.dlc.source_power_w,
                "dlc_harvested_power_w": None if leg.dlc is None else leg.dlc.harvested_power_w,
                "state_of_charge_end": leg.state_of_charge_end,
                "pack_state_of_charge_end": list(leg.pack_state_of_charge_end),
                "discharging_pack_end": None
                if leg.discharging_pack_end is None
                else leg.discharging_pack_end + 1,
            }
            for leg in plan.legs
        ],
        "not_available": not_available(plan),
    }


def not_available(plan: MissionPlan) -> dict[str, str]:
    """Each key of :func:`plan_dict` that is null, and why."""
    out: dict[str, str] = {}
    if plan.wind is None:
        out["wind"] = "no --wind given: the mission's own wind force is used (external_force_n)"
    if not math.isfinite(plan.margin_s):
        out["margin_s"] = "unbounded: the DLC harvest at the end outlasts the hover current"
    if plan.batteries_required is None:
        out["batteries_required"] = (
            f"even {plan.max_packs} packs do not fly the mission with the reserve"
        )
    if plan.point_of_no_return is None:
        out["point_of_no_return"] = "home is within reach with the reserve from every point"
    if plan.empty_time_s is None:
        out["empty_time_s"] = "the packs do not run dry during the mission"
    if plan.legs and plan.legs[0].dlc is None:
        for key in (
            "dlc_charge_as",
            "dlc_distance_m",
            "dlc_source_power_w",
            "dlc_harvested_power_w",
        ):
            out[f"legs[].{key}"] = NO_DLC
    if any(leg.discharging_pack_end is None for leg in plan.legs):
        out["legs[].discharging_pack_end"] = "no pack left above empty after that leg"
    return out


def _margin_text(plan: MissionPlan) -> str:
    m = plan.margin_s
    if not math.isfinite(m):
        return "unbounded (the DLC harvest outlasts the hover)"
    if m >= 0:
        return f"{m:.1f} s of hover left at the end, with the reserve"
    return f"short by {-m:.1f} s (the last pack reaches the reserve {-m:.1f} s before the end)"


def plan_lines(plan: MissionPlan) -> list[str]:
    """The plan as a readable table: the totals, the verdict, then one line per leg."""
    m = plan.mission
    w = plan.wind
    wind = (
        f"{w.speed_m_s:g} m/s from {w.from_deg:g} deg"
        if w is not None
        else "the mission's (" + ", ".join(f"{f:g}" for f in m.wind_force_n) + ") N"
    )
    if m.external_force_n is not None:
        wind = (
            "F_e given by the mission (" + ", ".join(f"{f:g}" for f in m.external_force_n) + ") N"
        )
    need = plan.batteries_required
    out = [
        f"mission {m.name}: {len(plan.legs)} legs, "
        f"{sum(leg.distance_m for leg in plan.legs):.0f} m, from {tuple(round(x, 1) for x in m.start_m)} m",
        f"packs {plan.packs}, reserve {plan.reserve_as:.0f} As a pack, wind {wind}",
        "",
        f"total time          {plan.total_time_s:10.1f} s",
        f"total energy        {plan.total_energy_j / 1e3:10.1f} kJ",
        f"total charge        {plan.total_charge_as:10.1f} As",
        f"feasible            {'yes' if plan.feasible else 'NO'}: {_margin_text(plan)}",
        "batteries required  " + (f"{need}" if need is not None else f"more than {plan.max_packs}"),
        "packs run dry       "
        + (
            "not during the mission"
            if plan.empty_time_s is None
            else f"at {plan.empty_time_s:.1f} s"
        ),
    ]
    q = plan.point_of_no_return
    if q is None:
        out.append("point of no return  none: home is within reach from every point of the route")
    else:
        lat, lon, alt = m.origin.to_global(*q.position_m)
        out.append(
            f"point of no return  leg {q.leg} ({q.progress:.3f}; mission item "
            f"{plan.legs[q.leg].seq}), {q.distance_m:.0f} m flown, "
            f"t = {q.time_s:.1f} s, at ({q.position_m[0]:.1f}, {q.position_m[1]:.1f}, "
            f"{q.position_m[2]:.1f}) m = {lat:.6f}, {lon:.6f}, {alt:.1f} m"
        )
    out += ["", *leg_lines(plan)]
    if plan.legs and plan.legs[0].dlc is None:
        out.append(f"DLC n/a: {NO_DLC}")
    return out


def _socs(leg: Leg) -> str:
    return "/".join(f"{100 * x:.0f}" for x in leg.pack_state_of_charge_end) + "%"


def leg_lines(plan: MissionPlan) -> list[str]:
    """One row per leg's travel (stages 1..5) and one per hold (stage 6, hovering or
    loitering at the waypoint); the packs' states of charge (flown to empty) at each
    leg's end, one figure a pack."""
    dlc = bool(plan.legs) and plan.legs[0].dlc is not None
    out = [
        f"{'leg':>4} {'row':<6} {'to E,N,U (m)':>18} {'dist m':>7} {'time s':>7} "
        f"{'energy kJ':>9} {'charge As':>9} {'DLC As':>7} {'end s':>7}  {'SoC packs':<12} "
        "stages 1-5 s",
    ]
    for leg in plan.legs:
        e = leg.end_m
        to = f"{e[0]:.0f}, {e[1]:.0f}, {e[2]:.0f}"
        stages = " ".join(f"{x:.2f}" for x in leg.stage_times_s[:5])
        harvest_travel = f"{leg.travel_charge_a * leg.travel_time_s:7.1f}" if dlc else f"{'n/a':>7}"
        held = leg.hold_s > 0
        out.append(
            f"{leg.index:>4} {'travel':<6} {to:>18} {leg.distance_m:7.1f} "
            f"{leg.travel_time_s:7.1f} {leg.travel_energy_j / 1e3:9.2f} "
            f"{leg.travel_charge_as:9.1f} {harvest_travel} "
            f"{leg.end_time_s - leg.hold_s:7.1f}  {'' if held else _socs(leg):<12} {stages}"
        )
        if held:
            harvest_hold = f"{leg.hold_charge_a * leg.hold_s:7.1f}" if dlc else f"{'n/a':>7}"
            out.append(
                f"{'':>4} {'hold':<6} {'(hover)':>18} {'':>7} {leg.hold_s:7.1f} "
                f"{leg.hold_energy_j / 1e3:9.2f} {leg.hold_charge_as:9.1f} {harvest_hold} "
                f"{leg.end_time_s:7.1f}  {_socs(leg)}"
            )
    return out


def sweep_dict(sweep: WindSweep) -> dict[str, Any]:
    """The wind sweep as JSON: the axes, one entry per speed x direction, the feasibility
    boundary per direction (null: not feasible even at the lowest speed)."""
    return {
        "speeds_m_s": list(sweep.speeds_m_s),
        "directions_from_deg": list(sweep.directions_deg),
        "packs": sweep.packs,
        "reserve_as": sweep.reserve_as,
        "points": [
            {
                "speed_m_s": p.speed_m_s,
                "from_deg": p.from_deg,
                "flyable": p.flyable,
                "feasible": p.feasible,
                "margin_s": _finite(p.margin_s),
                "total_time_s": p.total_time_s,
                "total_charge_as": p.total_charge_as,
            }
            for p in sweep.points
        ],
        "feasible_up_to_m_s": sweep.boundary_m_s(),
        "opposite_direction_max_difference_s": sweep.opposite_difference_s(),
        "not_available": {
            "points[].margin_s": "null where a leg cannot be flown in that wind (flyable "
            "false: the thrust does not exceed the external force) or the margin is "
            "unbounded (the DLC harvest outlasts the hover)",
            "feasible_up_to_m_s": "null for a direction in which even the lowest swept "
            "speed is not feasible",
        },
    }


def sweep_lines(sweep: WindSweep) -> list[str]:
    """The margin (s) by direction (rows) and speed (columns); 'x' a wind a leg cannot be
    flown in, 'inf' an unbounded margin."""

    def cell(p: SweepPoint) -> str:
        if p.margin_s is None:
            return "x"
        return "inf" if not math.isfinite(p.margin_s) else f"{p.margin_s:.1f}"

    head = "".join(f"{s:>8g}" for s in sweep.speeds_m_s)
    out = [
        f"wind sweep: margin (s) with the reserve on {sweep.packs} pack(s); rows the direction "
        "the wind blows from, columns its speed (m/s)",
        f"{'from deg':>8}{head}   feasible up to",
    ]
    bounds = sweep.boundary_m_s()
    for j, d in enumerate(sweep.directions_deg):
        cells = "".join(f"{cell(sweep.at(i, j)):>8}" for i in range(len(sweep.speeds_m_s)))
        b = bounds[j]
        out.append(f"{d:>8g}{cells}   {'none' if b is None else f'{b:g} m/s'}")
    diff = sweep.opposite_difference_s()
    if diff is not None:
        out.append(
            f"opposite directions (a head and a tail wind) differ by at most {diff:.3g} s "
            "(the six-stage model takes a constant force: the stage times swap, their sum stays)"
        )
    return out
