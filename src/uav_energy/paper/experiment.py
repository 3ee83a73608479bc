"""Section V of the paper: the numerical experiment, every quantity of it.

w_I = [100, 50, 50] m -> w_D = [160, 80, 100] m at v_max, against F_e = [-5, 3, -12.74] N;
then hover for 20 s communicating with P_U = 5 W while recharging by DLC. Two 3S packs of
36000 As: one powers the flight, WPT recharges the other.

The paper does not give the DLC source position or its power. We place the source on the
ground below the destination, w_s = [160, 80, 0] m (100 m below the hover point), and run
it at the eq. DLC2 bound, so that P0 = P_ch and the pack charges at I_ch: the paper's
constant-current assumption (footnote 1), and the reading under which its "gain of 2% of
B1 = 10800 As" is 10 A x 20 s / 10800 As = 1.85%.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from uav_energy.model import dlc, hover, kibam, motion
from uav_energy.model.load import CurrentMode, charge_current_a, stage_battery_currents_a
from uav_energy.model.motor import (
    MotorCoefficients,
    Variant,
    check_variant,
    coefficients,
    rotor_current_a,
    rotor_power_w,
)
from uav_energy.model.params import PHANTOM2_E300, VehicleParams

SQRT2 = float(np.sqrt(2.0))


@dataclass(frozen=True)
class Experiment:
    """The inputs of Section V (paper values; the DLC source is our stated assumption)."""

    initial_m: tuple[float, float, float] = (100.0, 50.0, 50.0)
    destination_m: tuple[float, float, float] = (160.0, 80.0, 100.0)
    external_force_n: tuple[float, float, float] = (-5.0, 3.0, -12.74)
    hover_duration_s: float = 20.0
    comm_power_w: float = 5.0
    dlc_source_m: tuple[float, float, float] = (160.0, 80.0, 0.0)
    dlc_source_power_w: float | None = None
    """None: the eq. DLC2 bound at the hover point."""
    battery_sizes_as: tuple[float, ...] = (10800.0, 36000.0)
    current_mode: CurrentMode = "paper"


PAPER_EXPERIMENT = Experiment()
PAPER_HOVER_SPEED_RAD_S = 956.29
"""Stated in Section V (Fig. 1 discussion)."""


@dataclass(frozen=True)
class PaperResult:
    """Every number of the experiment for one variant."""

    variant: Variant
    coefficients: MotorCoefficients
    hover_rotor_speed_rad_s: float
    max_thrust_n: float
    plan: motion.LegPlan
    hover_energy_j: float
    hover_power_w: float
    comm_energy_j: float
    dlc_distance_m: float
    dlc_efficiency: float
    dlc_source_power_w: float
    dlc_source_power_bound_w: float
    harvested_power_w: float
    harvested_energy_j: float
    hover_rotor_current_a: float
    hover_rotor_voltage_v: float
    discharge_current_hover_a: float
    charge_current_a: float
    travel_charge_as: float
    hover_comm_charge_as: float
    gamma: dict[str, dict[str, float]] = field(default_factory=dict)
    attenuation_per_m: float = 0.0

    @property
    def switching_times_s(self) -> list[float]:
        return [float(t) for t in self.plan.switching_times_s]

    @property
    def stage_energies_j(self) -> list[float]:
        return [float(e) for e in self.plan.stage_energies_j]

    def to_json(self) -> dict[str, Any]:
        p = self.plan
        return {
            "variant": self.variant,
            "hover_rotor_speed_rad_s": self.hover_rotor_speed_rad_s,
            "paper_hover_rotor_speed_rad_s": PAPER_HOVER_SPEED_RAD_S,
            "max_thrust_n": self.max_thrust_n,
            "coefficients": self.coefficients.as_dict(),
            "switching_times_s": {f"tau_{j + 1}": t for j, t in enumerate(self.switching_times_s)},
            "stage_durations_s": {
                f"stage_{s + 1}": float(d) for s, d in enumerate(p.stage_durations_s)
            },
            "stage_energies_j": {f"E_{s + 1}": e for s, e in enumerate(self.stage_energies_j)},
            "travel_time_s": float(p.travel_time_s),
            "travel_energy_j": float(p.travel_energy_j),
            "accel_force_n": float(p.accel_force_n),
            "brake_force_n": float(p.brake_force_n),
            "accel_distance_m": float(p.accel_distance_m),
            "brake_distance_m": float(p.brake_distance_m),
            "peak_speed_m_s": float(p.peak_speed_m_s),
            "attitudes_rad": {
                "hover": [float(p.hover_start.pitch_rad), float(p.hover_start.roll_rad)],
                "accelerating": [float(p.accelerating.pitch_rad), float(p.accelerating.roll_rad)],
                "braking": [float(p.braking.pitch_rad), float(p.braking.roll_rad)],
            },
            "hover_energy_j": self.hover_energy_j,
            "hover_power_w": self.hover_power_w,
            "comm_energy_j": self.comm_energy_j,
            "harvested_energy_j": self.harvested_energy_j,
            "dlc": {
                "attenuation_per_m": self.attenuation_per_m,
                "distance_m": self.dlc_distance_m,
                "efficiency_nu": self.dlc_efficiency,
                "source_power_w": self.dlc_source_power_w,
                "source_power_bound_w": self.dlc_source_power_bound_w,
                "harvested_power_w": self.harvested_power_w,
            },
            "currents_a": {
                "hover_rotor": self.hover_rotor_current_a,
                "hover_discharge": self.discharge_current_hover_a,
                "wpt_charge": self.charge_current_a,
            },
            "hover_rotor_voltage_v": self.hover_rotor_voltage_v,
            "charge_as": {"travel": self.travel_charge_as, "hover_comm": self.hover_comm_charge_as},
            "gamma": self.gamma,
        }


def gamma_by_battery_size(
    vehicle: VehicleParams,
    travel_profile: list[kibam.CurrentSegment],
    hover_discharge_a: float,
    charge_a: float,
    hover_duration_s: float,
    battery_sizes_as: tuple[float, ...],
) -> dict[str, dict[str, float]]:
    """gamma = 1 - y(t_f)/y(t_0) (Fig. 5) through the KiBaM closed form, per pack size.

    ``travel``: the discharging pack over the six stages; ``hover_comm``: over the hover;
    ``total_without_wpt``: both; ``with_wpt``: both, with the DLC charge going into the same
    pack while hovering; ``wpt_charging_pack``: the second pack, charged during the hover
    (negative = gained); ``wpt_gain``: gamma without minus gamma with WPT.
    """
    from dataclasses import replace

    out: dict[str, dict[str, float]] = {}
    for size in battery_sizes_as:
        b = replace(vehicle.battery, capacity_as=float(size))
        full = kibam.KibamState.full(b)
        hov = [kibam.CurrentSegment(-hover_discharge_a, hover_duration_s)]
        hov_wpt = [kibam.CurrentSegment(charge_a - hover_discharge_a, hover_duration_s)]

        def g(profile: list[kibam.CurrentSegment], b: Any = b, full: Any = full) -> float:
            states = kibam.run_profile(b, full, profile)
            return kibam.consumed_fraction(full, states[-1])

        without = g(travel_profile + hov)
        with_wpt = g(travel_profile + hov_wpt)
        out[f"{size:g}"] = {
            "travel": g(travel_profile),
            "hover_comm": g(hov),
            "total_without_wpt": without,
            "with_wpt": with_wpt,
            "wpt_charging_pack": g([kibam.CurrentSegment(charge_a, hover_duration_s)]),
            "wpt_gain": without - with_wpt,
        }
    return out


def run_experiment(
    vehicle: VehicleParams = PHANTOM2_E300,
    experiment: Experiment = PAPER_EXPERIMENT,
    variant: Variant = "corrected",
) -> PaperResult:
    """Compute every quantity of Section V for ``variant``."""
    check_variant(variant)
    af, m = vehicle.airframe, vehicle.motor
    c = coefficients(m, variant)
    fe = np.asarray(experiment.external_force_n, dtype=float)
    v_h = float(hover.hover_rotor_speed_rad_s(af, fe))
    plan = motion.plan_leg(
        af, c, experiment.initial_m, experiment.destination_m, fe, variant=variant
    )
    e_hov = float(hover.hover_energy_j(c, af, fe, experiment.hover_duration_s))
    e_comm = float(hover.comm_energy_j(experiment.comm_power_w, experiment.hover_duration_s))

    d = float(dlc.distance_m(experiment.destination_m, experiment.dlc_source_m))
    nu = float(dlc.transmission_efficiency(vehicle.dlc, d))
    p_ch = vehicle.battery.max_charge_power_w
    bound = float(dlc.max_source_power_w(vehicle.dlc, nu, p_ch))
    p_s = bound if experiment.dlc_source_power_w is None else experiment.dlc_source_power_w
    p0 = float(dlc.harvested_power_w(vehicle.dlc, p_s, nu, p_ch))
    e_harv = float(
        dlc.harvested_energy_j(vehicle.dlc, p_s, nu, experiment.hover_duration_s, p_ch, variant)
    )

    i_rotor = float(rotor_current_a(m, v_h))
    e_rotor = float(rotor_power_w(m, v_h)) / i_rotor
    mode = experiment.current_mode
    if mode == "paper":
        i_hover = 4.0 * i_rotor + experiment.comm_power_w / vehicle.comm.transceiver_voltage_v
    else:
        i_hover = (4.0 * float(rotor_power_w(m, v_h)) + experiment.comm_power_w) / (
            vehicle.battery.nominal_voltage_v
        )
    i_charge = float(charge_current_a(vehicle, p0))
    stage_i = stage_battery_currents_a(vehicle, float(plan.rotor_speed_rad_s), mode)
    travel_profile = [
        kibam.CurrentSegment(-float(i), float(t))
        for i, t in zip(stage_i, plan.stage_durations_s, strict=True)
    ]
    gamma = gamma_by_battery_size(
        vehicle,
        travel_profile,
        i_hover,
        i_charge,
        experiment.hover_duration_s,
        experiment.battery_sizes_as,
    )
    return PaperResult(
        variant=variant,
        coefficients=c,
        hover_rotor_speed_rad_s=v_h,
        max_thrust_n=af.max_thrust_n,
        plan=plan,
        hover_energy_j=e_hov,
        hover_power_w=e_hov / experiment.hover_duration_s,
        comm_energy_j=e_comm,
        dlc_distance_m=d,
        dlc_efficiency=nu,
        dlc_source_power_w=float(p_s),
        dlc_source_power_bound_w=bound,
        harvested_power_w=p0,
        harvested_energy_j=e_harv,
        hover_rotor_current_a=i_rotor,
        hover_rotor_voltage_v=e_rotor,
        discharge_current_hover_a=i_hover,
        charge_current_a=i_charge,
        travel_charge_as=float(np.dot(stage_i, plan.stage_durations_s)),
        hover_comm_charge_as=i_hover * experiment.hover_duration_s,
        gamma=gamma,
        attenuation_per_m=dlc.attenuation_per_m(vehicle.dlc),
    )
