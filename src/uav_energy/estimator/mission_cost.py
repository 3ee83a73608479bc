"""Pricing what is left to fly: the rest of the mission, or the way home, with the model.

Every leg is planned with ``motion.plan_leg`` (all remaining legs at once, vectorised) from
rest at its start; the current leg is re-planned from where the vehicle is, also from rest
(the six-stage model has no in-flight entry; the error is the unspent braking of one leg).
Battery currents per stage and while hovering come from ``model.load``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uav_energy.model import hover, motion
from uav_energy.model.load import (
    CurrentMode,
    discharge_current_a,
    hover_battery_current_a,
    stage_battery_currents_a,
)
from uav_energy.model.motor import MotorCoefficients, rotor_power_w
from uav_energy.model.params import VehicleParams

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Cost:
    time_s: float
    energy_j: float
    charge_as: float
    segments: tuple[tuple[float, float], ...]
    """(battery discharge current A, duration s), in flight order."""
    end_hover_current_a: float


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
    """
    af = vehicle.airframe
    v = af.max_rotor_speed_rad_s if rotor_speed_rad_s is None else rotor_speed_rad_s
    v_h = float(hover.hover_rotor_speed_rad_s(af, external_force_n))
    p_hover_motors = 4.0 * float(rotor_power_w(vehicle.motor, v_h))
    holds = np.asarray(holds_s, dtype=float).copy()
    if first_hold_s is not None and len(holds):
        holds[0] = first_hold_s
    comm = np.asarray(hold_comm_w, dtype=float)
    if len(points_m) == 0:
        i_h = hover_battery_current_a(vehicle, v_h, mode, 0.0)
        return Cost(0.0, 0.0, 0.0, (), i_h)
    starts = np.vstack([np.asarray(start_m, dtype=float)[None, :], points_m[:-1]])
    plan = motion.plan_leg(af, coeffs, starts, points_m, external_force_n, rotor_speed_rad_s=v)
    stage_i = stage_battery_currents_a(vehicle, v, mode, travel_comm_w)
    durations = np.asarray(plan.stage_durations_s).reshape(len(points_m), 5)
    # one call for every hold: the hover current is affine in the comm power
    hover_i = np.asarray(
        discharge_current_a(vehicle, np.full((len(comm), 4), v_h), 0.0, comm, mode), dtype=float
    ).reshape(len(comm))
    segments: list[tuple[float, float]] = []
    stage_list = [float(x) for x in stage_i]
    for leg, hold, i_hold in zip(durations.tolist(), holds.tolist(), hover_i.tolist(), strict=True):
        for i_stage, d in zip(stage_list, leg, strict=True):
            if d > 0:
                segments.append((i_stage, d))
        if hold > 0:
            segments.append((i_hold, hold))
    leg_time = float(durations.sum())
    hold_time = float(holds.sum())
    energy = (
        float(np.sum(plan.stage_energies_j))
        + travel_comm_w * leg_time
        + float(np.dot(holds, p_hover_motors + comm))
    )
    charge = float(np.sum(durations @ stage_i) + np.dot(holds, hover_i))
    return Cost(leg_time + hold_time, energy, charge, tuple(segments), float(hover_i[-1]))
