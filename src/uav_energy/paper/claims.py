"""The claims Section V makes about Figs. 1-5, each checked against the model's own sweeps.

Nothing here is a stored verdict: every claim is re-evaluated from the sweeps of
:mod:`uav_energy.paper.sweeps`, and the evidence string carries the numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uav_energy.model.motor import Variant
from uav_energy.model.params import PHANTOM2_E300, VehicleParams
from uav_energy.paper import sweeps
from uav_energy.paper.experiment import (
    PAPER_EXPERIMENT,
    PAPER_HOVER_SPEED_RAD_S,
    Experiment,
    run_experiment,
)

PAPER_Z_WIND_BOUNDS_N = (-4.0, 35.06)
PAPER_WPT_GAIN_FRACTION = 0.02
PAPER_WPT_BATTERY_AS = 10800.0


@dataclass(frozen=True)
class Claim:
    figure: str
    text: str
    confirmed: bool
    evidence: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "confirmed", bool(self.confirmed))  # numpy bools -> bool


def _monotone(y: np.ndarray, decreasing: bool) -> bool:
    d = np.diff(y)
    return bool(np.all(d <= 1e-12 * np.abs(y[:-1]))) if decreasing else bool(np.all(d >= -1e-12))


def _r2_linear(x: np.ndarray, y: np.ndarray) -> float:
    coef = np.polyfit(x, y, 1)
    resid = y - np.polyval(coef, x)
    return float(1.0 - np.sum(resid**2) / np.sum((y - y.mean()) ** 2))


def check_claims(
    vehicle: VehicleParams = PHANTOM2_E300,
    experiment: Experiment = PAPER_EXPERIMENT,
    variant: Variant = "corrected",
) -> list[Claim]:
    out: list[Claim] = []
    res = run_experiment(vehicle, experiment, variant)

    # Fig. 1
    f1 = sweeps.fig1_rotor_speed(vehicle, experiment, variant=variant)
    t, e = f1.series["travel_time_s"], f1.series["travel_energy_j"]
    rel = abs(res.hover_rotor_speed_rad_s - PAPER_HOVER_SPEED_RAD_S) / PAPER_HOVER_SPEED_RAD_S
    out.append(
        Claim(
            "1",
            "v_h = 956.29 rad/s",
            rel < 1e-4,
            f"v_h = {res.hover_rotor_speed_rad_s:.4f} rad/s (relative difference {rel:.1e})",
        )
    )
    out.append(
        Claim(
            "1",
            "travel time decreases with rotor speed",
            _monotone(t, True),
            f"tau_14 from {t[0]:.1f} s near v_h to {t[-1]:.2f} s at {f1.x[-1]:.1f} rad/s",
        )
    )
    out.append(
        Claim(
            "1",
            "travel energy decreases with rotor speed",
            _monotone(e, True),
            f"E_trav from {e[0]:.0f} J near v_h to {e[-1]:.0f} J at {f1.x[-1]:.1f} rad/s; "
            f"minimum {e.min():.0f} J at {f1.x[int(np.argmin(e))]:.1f} rad/s",
        )
    )
    out.append(
        Claim(
            "1",
            "time and energy blow up as v -> v_h",
            bool(t[0] > 5 * t[-1] and e[0] > 5 * e[-1]),
            f"at v = 1.0005 v_h: tau_14 x{t[0] / t[-1]:.1f}, E_trav x{e[0] / e[-1]:.1f} of the v_max value",
        )
    )

    # Fig. 2
    f2 = sweeps.fig2_distance(vehicle, experiment, variant=variant)
    ex, ey, ez = (f2.series[f"travel_energy_{a}_j"] for a in sweeps.AXES)
    at = -1
    out.append(
        Claim(
            "2",
            "moving vertically (+z) costs the most energy",
            bool(np.all(ez > np.maximum(ex, ey))),
            f"at {f2.x[at]:.0f} m: E_x = {ex[at]:.0f} J, E_y = {ey[at]:.0f} J, E_z = {ez[at]:.0f} J",
        )
    )
    out.append(
        Claim(
            "2",
            "moving along +y costs less than along +x (F_e,y > 0 helps, F_e,x < 0 hinders)",
            bool(np.all(ey < ex)),
            f"at {f2.x[at]:.0f} m: E_y/E_x = {ey[at] / ex[at]:.3f}",
        )
    )

    # Fig. 3
    f3 = sweeps.fig3_wind(vehicle, experiment, variant=variant)
    for axis in ("x", "y"):
        s = f3[axis]
        eh = s.series["hover_energy_j"]
        k = int(np.argmin(eh))
        sym = float(np.max(np.abs(eh - eh[::-1])) / eh.max())
        out.append(
            Claim(
                "3",
                f"E_hov vs F_w along {axis} is a parabola-like bowl, best at F_w = 0",
                bool(abs(s.x[k]) <= np.diff(s.x)[0] and sym < 1e-9),
                f"minimum {eh[k]:.0f} J at F_w = {s.x[k]:.3f} N; symmetric to {sym:.0e}; "
                f"bounds +/-{s.x[-1]:.2f} N",
            )
        )
    z = f3["z"]
    ez_h = z.series["hover_energy_j"]
    mg = vehicle.airframe.weight_n
    lo, hi = z.x[0], z.x[-1]
    falling = (z.x >= 0) & (z.x <= mg)
    rising = z.x >= mg
    out.append(
        Claim(
            "3",
            "along z, F_w in [0, 12.74] N counters gravity and lowers E_hov",
            _monotone(ez_h[falling], True),
            f"E_hov {ez_h[falling][0]:.0f} J at 0 N -> {ez_h[falling][-1]:.0f} J at {mg:.2f} N",
        )
    )
    out.append(
        Claim(
            "3",
            "along z, the lower wind bound is -4 N (from the maximum thrust)",
            abs(lo - PAPER_Z_WIND_BOUNDS_N[0]) < 0.1,
            f"bound m g - F = {lo:.2f} N",
        )
    )
    out.append(
        Claim(
            "3",
            "along z, the upper wind bound is 35.06 N",
            abs(hi - PAPER_Z_WIND_BOUNDS_N[1]) < 0.1,
            f"the maximum thrust F = {vehicle.airframe.max_thrust_n:.2f} N bounds it at m g + F = "
            f"{hi:.2f} N; 35.06 N would need F = {PAPER_Z_WIND_BOUNDS_N[1] - mg:.2f} N, "
            f"inconsistent with the paper's own lower bound",
        )
    )
    r2 = min(_r2_linear(z.x[rising], ez_h[rising]), _r2_linear(z.x[~rising], ez_h[~rising]))
    out.append(
        Claim(
            "3",
            "along z, E_hov evolves linearly with F_w",
            r2 > 0.999,
            f"piecewise linear fit R^2 >= {r2:.5f} (|F_e| is linear in F_w; E_hov is a "
            "polynomial in sqrt(|F_e|) dominated by the D_f v^2 term)",
        )
    )

    # Fig. 4
    f4 = sweeps.fig4_dlc(vehicle, experiment, variant=variant)
    energies = [v for k, v in f4.series.items() if k.startswith("harvested_energy")]
    effs = [v for k, v in f4.series.items() if k.startswith("efficiency")]
    out.append(
        Claim(
            "4",
            "E_harv and zeta degrade with distance",
            all(_monotone(v, True) for v in energies + effs),
            f"E_harv({f4.x[-1]:.0f} m) / E_harv(0) = "
            + ", ".join(f"{v[-1] / max(v[0], 1e-30):.2f}" for v in energies),
        )
    )
    e_stack = np.stack(energies)
    z_stack = np.stack(effs)
    e_up = bool(np.all(np.diff(e_stack, axis=0) >= -1e-9))
    z_up = bool(np.all(np.diff(z_stack, axis=0) >= -1e-12))
    clipped = vehicle.battery.max_charge_power_w * experiment.hover_duration_s
    out.append(
        Claim(
            "4",
            "a larger P_s improves E_harv",
            e_up,
            f"at every distance E_harv is non-decreasing in P_s (capped at P_ch dt = {clipped:.0f} J)",
        )
    )
    out.append(
        Claim(
            "4",
            "a larger P_s improves the efficiency zeta",
            z_up,
            "only where P0 < P_ch: once the receiver saturates at P_ch = I_ch e_nom, "
            "zeta = P_ch/P_s falls as P_s grows"
            if not z_up
            else "zeta rises with P_s everywhere",
        )
    )

    # Fig. 5
    f5 = sweeps.fig5_gamma(vehicle, experiment, variant=variant)
    g_t, g_h = f5.series["gamma_travel"], f5.series["gamma_hover_comm"]
    out.append(
        Claim(
            "5",
            "gamma decreases as the battery grows",
            _monotone(g_h, True) and _monotone(g_t, True),
            f"hover+comm gamma {g_h[0]:.3f} at {f5.x[0]:.0f} As -> {g_h[-1]:.4f} at {f5.x[-1]:.0f} As",
        )
    )
    out.append(
        Claim(
            "5",
            "hovering + communication consumes more than travelling",
            bool(np.all(g_h > g_t)),
            f"charge {res.hover_comm_charge_as:.0f} As (hover+comm) vs {res.travel_charge_as:.0f} As (travel)",
        )
    )
    key = f"{PAPER_WPT_BATTERY_AS:g}"
    gains = run_experiment(
        vehicle,
        Experiment(**{**experiment.__dict__, "battery_sizes_as": (PAPER_WPT_BATTERY_AS,)}),
        variant,
    ).gamma[key]
    gain = gains["wpt_gain"]
    out.append(
        Claim(
            "5",
            "WPT gains 2% of B1 = 10800 As",
            abs(gain - PAPER_WPT_GAIN_FRACTION) < 0.0025,
            f"gain {100 * gain:.2f}% of 10800 As (I_ch x 20 s = "
            f"{res.charge_current_a * experiment.hover_duration_s:.0f} As), i.e. 2% rounded",
        )
    )
    return out
