#!/usr/bin/env python3
"""Benchmark: the five figure sweeps at N points each, vectorised vs a plain Python loop
calling the same model functions one point at a time, in the same process.

Reports wall time per sweep and the speed-up ratio loop/vectorised (machines are noisy:
read the ratio, not the seconds). Usage: python tools/bench_model.py [--points 10000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from uav_energy.model import dlc, hover, kibam, motion
from uav_energy.model.load import stage_battery_currents_a
from uav_energy.model.motor import coefficients
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.paper import sweeps
from uav_energy.paper.experiment import PAPER_EXPERIMENT, run_experiment

V = PHANTOM2_E300
E = PAPER_EXPERIMENT
C = coefficients(V.motor)
FE = np.asarray(E.external_force_n)


def loop_fig1(x):
    return [
        float(motion.plan_leg(V.airframe, C, E.initial_m, E.destination_m, FE, v).travel_energy_j)
        for v in x
    ]


def loop_fig2(x):
    start = np.asarray(E.initial_m)
    out = []
    for k in range(3):
        for d in x:
            end = start + d * np.eye(3)[k]
            out.append(float(motion.plan_leg(V.airframe, C, start, end, FE).travel_energy_j))
    return out


def loop_fig3(n):
    out = []
    for k, axis in enumerate(sweeps.AXES):
        lo, hi = sweeps.wind_bounds_n(V, axis)
        for fw in np.linspace(lo, hi, n)[1:-1]:
            fe = hover.external_force_n(V.airframe, fw * np.eye(3)[k])
            out.append(float(hover.hover_energy_j(C, V.airframe, fe, E.hover_duration_s)))
    return out


def loop_fig4(x):
    p_ch = V.battery.max_charge_power_w
    out = []
    for ps in (100.0, 200.0, 300.0, 500.0):
        for d in x:
            nu = float(dlc.transmission_efficiency(V.dlc, d))
            out.append(float(dlc.harvested_energy_j(V.dlc, ps, nu, E.hover_duration_s, p_ch)))
    return out


def loop_fig5(sizes):
    from dataclasses import replace

    res = run_experiment()
    stage_i = stage_battery_currents_a(V, float(res.plan.rotor_speed_rad_s), E.current_mode)
    profile = [
        kibam.CurrentSegment(-float(i), float(t))
        for i, t in zip(stage_i, res.plan.stage_durations_s, strict=True)
    ]
    profile.append(kibam.CurrentSegment(-res.discharge_current_hover_a, E.hover_duration_s))
    out = []
    for b in sizes:
        bat = replace(V.battery, capacity_as=float(b))
        full = kibam.KibamState.full(bat)
        out.append(kibam.consumed_fraction(full, kibam.run_profile(bat, full, profile)[-1]))
    return out


def timed(fn, *args, repeat=3):
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn(*args)
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=10_000)
    ap.add_argument(
        "--loop-points",
        type=int,
        default=None,
        help="points for the plain loop (default: the same points; a smaller "
        "number is scaled linearly to --points, for a quick look)",
    )
    args = ap.parse_args()
    n = args.points
    m = n if args.loop_points is None else args.loop_points
    v_h = float(hover.hover_rotor_speed_rad_s(V.airframe, FE))
    cases = [
        (
            "fig1 rotor speed",
            lambda: sweeps.fig1_rotor_speed(n=n),
            loop_fig1,
            np.linspace(v_h * 1.0005, 1047.197, m),
        ),
        (
            "fig2 distance x3",
            lambda: sweeps.fig2_distance(n=n),
            loop_fig2,
            np.linspace(0.5, 200, m),
        ),
        ("fig3 wind x3", lambda: sweeps.fig3_wind(n=n), loop_fig3, m),
        ("fig4 DLC x4", lambda: sweeps.fig4_dlc(n=n), loop_fig4, np.linspace(0, 3000, m)),
        ("fig5 gamma", lambda: sweeps.fig5_gamma(n=n), loop_fig5, np.linspace(3600, 36000, m)),
    ]
    print(f"{'sweep':<18} {'vectorised (s)':>15} {'loop (s, scaled)':>17} {'ratio loop/vec':>15}")
    for name, vec, loop, arg in cases:
        t_vec = timed(vec)
        t_loop = timed(loop, arg, repeat=1) * (n / m)
        print(f"{name:<18} {t_vec:>15.4f} {t_loop:>17.3f} {t_loop / t_vec:>15.1f}", flush=True)
    scaled = "" if m == n else f"; the loop ran {m} points, scaled linearly to {n}"
    print(f"({n} points per sweep{scaled})")


if __name__ == "__main__":
    main()
