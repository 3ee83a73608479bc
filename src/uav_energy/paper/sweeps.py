"""The sweeps behind Figs. 1-5 (vectorised), and the paper's claims checked against them.

Each ``figN`` function returns plain arrays; :func:`check_claims` states each claim the
paper makes about a figure and whether the corrected model confirms it, with the numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uav_energy.model import dlc, hover, kibam, motion
from uav_energy.model.load import stage_battery_currents_a
from uav_energy.model.motor import Variant, coefficients
from uav_energy.model.params import PHANTOM2_E300, VehicleParams
from uav_energy.paper.experiment import (
    PAPER_EXPERIMENT,
    Experiment,
    run_experiment,
)

AXES = ("x", "y", "z")


@dataclass(frozen=True)
class Sweep:
    """x values and named y series of one figure."""

    x: np.ndarray
    series: dict[str, np.ndarray]


def fig1_rotor_speed(
    vehicle: VehicleParams = PHANTOM2_E300,
    experiment: Experiment = PAPER_EXPERIMENT,
    n: int = 400,
    variant: Variant = "corrected",
    top_rad_s: float | None = None,
) -> Sweep:
    """tau_14 and E_trav vs rotor speed v in (v_h, v_max] (Fig. 1)."""
    af = vehicle.airframe
    fe = np.asarray(experiment.external_force_n)
    v_h = float(hover.hover_rotor_speed_rad_s(af, fe))
    top = af.max_rotor_speed_rad_s if top_rad_s is None else top_rad_s
    v = np.linspace(v_h * 1.0005, top, n)
    plan = motion.plan_leg(
        af,
        coefficients(vehicle.motor, variant),
        experiment.initial_m,
        experiment.destination_m,
        fe,
        rotor_speed_rad_s=v,
        variant=variant,
    )
    return Sweep(v, {"travel_time_s": plan.travel_time_s, "travel_energy_j": plan.travel_energy_j})


def fig2_distance(
    vehicle: VehicleParams = PHANTOM2_E300,
    experiment: Experiment = PAPER_EXPERIMENT,
    n: int = 400,
    variant: Variant = "corrected",
    max_distance_m: float = 200.0,
) -> Sweep:
    """tau_14 and E_trav vs distance flown from w_I along +x, +y, +z (Fig. 2)."""
    d = np.linspace(max_distance_m / n, max_distance_m, n)
    c = coefficients(vehicle.motor, variant)
    fe = np.asarray(experiment.external_force_n)
    start = np.asarray(experiment.initial_m, dtype=float)
    series: dict[str, np.ndarray] = {}
    for k, axis in enumerate(AXES):
        end = start + d[:, None] * np.eye(3)[k]
        plan = motion.plan_leg(vehicle.airframe, c, start, end, fe, variant=variant)
        series[f"travel_time_{axis}_s"] = plan.travel_time_s
        series[f"travel_energy_{axis}_j"] = plan.travel_energy_j
    return Sweep(d, series)


def wind_bounds_n(vehicle: VehicleParams, axis: str) -> tuple[float, float]:
    """Range of wind force F_w along ``axis`` that the UAV can hold: |F_w e + m g| <= F."""
    F = vehicle.airframe.max_thrust_n
    mg = vehicle.airframe.weight_n
    if axis == "z":
        return (mg - F, mg + F)
    half = float(np.sqrt(F**2 - mg**2))
    return (-half, half)


def fig3_wind(
    vehicle: VehicleParams = PHANTOM2_E300,
    experiment: Experiment = PAPER_EXPERIMENT,
    n: int = 401,
    variant: Variant = "corrected",
) -> dict[str, Sweep]:
    """E_hov vs wind force F_w along x, y, z, within the bounds the maximum thrust allows."""
    c = coefficients(vehicle.motor, variant)
    out = {}
    for k, axis in enumerate(AXES):
        lo, hi = wind_bounds_n(vehicle, axis)
        fw = np.linspace(lo, hi, n)
        fe = hover.external_force_n(vehicle.airframe, fw[:, None] * np.eye(3)[k])
        # The bounds are exact; guard the last ulp so the end points stay feasible.
        norm = np.linalg.norm(fe, axis=-1)
        scale = vehicle.airframe.max_thrust_n / np.where(norm > 0, norm, 1.0)
        fe = fe * np.minimum(1.0, scale)[:, None]
        e = hover.hover_energy_j(c, vehicle.airframe, fe, experiment.hover_duration_s)
        out[axis] = Sweep(fw, {"hover_energy_j": e})
    return out


def fig4_dlc(
    vehicle: VehicleParams = PHANTOM2_E300,
    experiment: Experiment = PAPER_EXPERIMENT,
    n: int = 400,
    source_powers_w: tuple[float, ...] = (100.0, 200.0, 300.0, 500.0),
    max_distance_m: float = 3000.0,
    variant: Variant = "corrected",
) -> Sweep:
    """E_harv over the hover and efficiency zeta = P0/P_s vs source distance, per P_s (Fig. 4)."""
    d = np.linspace(0.0, max_distance_m, n)
    nu = dlc.transmission_efficiency(vehicle.dlc, d)
    p_ch = vehicle.battery.max_charge_power_w
    series: dict[str, np.ndarray] = {}
    for ps in source_powers_w:
        e = dlc.harvested_energy_j(vehicle.dlc, ps, nu, experiment.hover_duration_s, p_ch, variant)
        p0 = dlc.harvested_power_w(vehicle.dlc, ps, nu, p_ch)
        series[f"harvested_energy_{ps:g}w_j"] = e
        series[f"efficiency_{ps:g}w"] = dlc.efficiency(p0, ps)
    return Sweep(d, series)


def fig5_gamma(
    vehicle: VehicleParams = PHANTOM2_E300,
    experiment: Experiment = PAPER_EXPERIMENT,
    n: int = 200,
    variant: Variant = "corrected",
    sizes_as: tuple[float, float] = (3600.0, 36000.0),
) -> Sweep:
    """gamma vs battery size for travel, hover+comm and with WPT (Fig. 5), vectorised:
    KiBaM wells for every pack size at once (the closed form broadcasts over currents and
    durations; here over B through the initial state)."""
    res = run_experiment(vehicle, experiment, variant)
    sizes = np.linspace(sizes_as[0], sizes_as[1], n)
    battery = vehicle.battery
    w = battery.splitting_factor

    def gamma(segments: list[tuple[float, float]]) -> np.ndarray:
        y1, y2 = w * sizes, (1.0 - w) * sizes
        for current, dt in segments:
            y1, y2 = kibam.wells(battery, y1, y2, current, dt)
        return 1.0 - (y1 + y2) / sizes

    stage_i = stage_battery_currents_a(
        vehicle, float(res.plan.rotor_speed_rad_s), experiment.current_mode
    )
    travel = [
        (-float(i), float(t)) for i, t in zip(stage_i, res.plan.stage_durations_s, strict=True)
    ]
    hov = [(-res.discharge_current_hover_a, experiment.hover_duration_s)]
    hov_wpt = [(res.charge_current_a - res.discharge_current_hover_a, experiment.hover_duration_s)]
    return Sweep(
        sizes,
        {
            "gamma_travel": gamma(travel),
            "gamma_hover_comm": gamma(hov),
            "gamma_total": gamma(travel + hov),
            "gamma_total_with_wpt": gamma(travel + hov_wpt),
            "gamma_wpt_charging_pack": gamma([(res.charge_current_a, experiment.hover_duration_s)]),
        },
    )
