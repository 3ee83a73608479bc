"""The plan as a PNG (matplotlib, no pyplot state): the route seen from above coloured by
the packs' state of charge, with the point of no return marked; and the charge against
time. The wind sweep as a polar PNG: the margin over wind speed and direction."""

from __future__ import annotations

import os
from pathlib import Path

from uav_energy.outputs import save_figure
from uav_energy.planner.mission_plan import MissionPlan
from uav_energy.planner.wind_sweep import WindSweep


def plan_figure(plan: MissionPlan, path: str | os.PathLike[str]) -> Path:
    """Write the figure of ``plan`` to ``path`` through the output guard."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 10))
    ax_map, ax_t = fig.subplots(2, 1, gridspec_kw={"height_ratios": [3, 2]})
    pts = plan.route_points
    east = [q.position_m[0] for q in pts]
    north = [q.position_m[1] for q in pts]
    soc = [100.0 * q.state_of_charge for q in pts]
    ax_map.plot(east, north, "-", color="0.7", lw=0.8, zorder=1)
    sc = ax_map.scatter(east, north, c=soc, cmap="viridis", vmin=0, vmax=100, s=14, zorder=2)
    fig.colorbar(sc, ax=ax_map, label="state of charge (%), reserve kept")
    ax_map.plot([0.0], [0.0], "k^", ms=9, label="home")
    held = [leg for leg in plan.legs if leg.hold_s > 0]
    if held:
        ax_map.scatter(
            [leg.end_m[0] for leg in held],
            [leg.end_m[1] for leg in held],
            marker="s",
            facecolors="none",
            edgecolors="0.3",
            s=30,
            lw=0.7,
            label="hold / loiter (stage 6)",
            zorder=2.5,
        )
    q = plan.point_of_no_return
    if q is not None:
        ax_map.plot(
            [q.position_m[0]],
            [q.position_m[1]],
            "rX",
            ms=13,
            label=f"point of no return (leg {q.leg}, {q.distance_m:.0f} m, {q.time_s:.0f} s)",
        )
    bad = [p for p in pts if not p.can_return]
    if bad:
        ax_map.scatter(
            [p.position_m[0] for p in bad],
            [p.position_m[1] for p in bad],
            facecolors="none",
            edgecolors="tab:red",
            s=40,
            lw=0.8,
            label="cannot return home with the reserve",
            zorder=3,
        )
    ax_map.set_xlabel("east (m)")
    ax_map.set_ylabel("north (m)")
    ax_map.set_aspect("equal", adjustable="datalim")
    verdict = "feasible" if plan.feasible else "NOT feasible"
    ax_map.set_title(
        f"{plan.mission.name}: {plan.total_time_s:.0f} s, {plan.total_charge_as:.0f} As on "
        f"{plan.packs} pack(s): {verdict}"
    )
    ax_map.legend(loc="best", fontsize=8)

    t = [x.time_s for x in plan.trace]
    for k in range(plan.packs):
        ax_t.plot(t, [x.available_as[k] for x in plan.trace], lw=1.2, label=f"pack {k + 1}")
    ax_t.axhline(plan.reserve_as, color="tab:purple", ls="--", lw=0.9, label="reserve (a pack)")
    if q is not None:
        ax_t.axvline(q.time_s, color="tab:red", ls=":", label="point of no return")
    if plan.empty_time_s is not None:
        ax_t.axvline(plan.empty_time_s, color="k", ls="--", lw=0.9, label="packs run dry")
    ax_t.axvline(plan.total_time_s, color="0.5", lw=0.9, label="mission end")
    ax_t.set_xlabel("time since the start (s)")
    ax_t.set_ylabel("available charge y1 (A s), flown to empty")
    ax_t.legend(loc="upper right", fontsize=8)
    # the charge drawn along the route: each leg's travel, then its hold
    ax_q = ax_t.twinx()
    times, drawn, total_as = [0.0], [0.0], 0.0
    for leg in plan.legs:
        total_as += leg.travel_charge_as
        times.append(leg.end_time_s - leg.hold_s)
        drawn.append(total_as)
        if leg.hold_s > 0:
            total_as += leg.hold_charge_as
            times.append(leg.end_time_s)
            drawn.append(total_as)
    ax_q.plot(
        times,
        drawn,
        color="0.35",
        lw=1.0,
        ls="-.",
        label="charge drawn (all packs, the DLC harvest not netted)",
    )
    ax_q.set_ylabel("charge drawn since the start (A s)")
    ax_q.legend(loc="center right", fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    return Path(path)


def sweep_figure(sweep: WindSweep, path: str | os.PathLike[str], title: str) -> Path:
    """The margin over wind speed (radius) and the direction it blows from (compass, north
    up, clockwise) as a polar PNG, the feasibility boundary (margin 0) drawn; written to
    ``path`` through the output guard."""
    import numpy as np
    from matplotlib.figure import Figure

    speeds = np.asarray(sweep.speeds_m_s, dtype=float)
    dirs = np.asarray(sweep.directions_deg, dtype=float)
    grid = np.full((len(speeds), len(dirs)), np.nan)
    for i in range(len(speeds)):
        for j in range(len(dirs)):
            m = sweep.at(i, j).margin_s
            if m is not None:
                grid[i, j] = m
    finite = grid[np.isfinite(grid)]
    cap = float(np.max(np.abs(finite))) if finite.size else 1.0
    grid = np.where(np.isposinf(grid), cap, grid)  # an unbounded margin drawn at the top
    # close the circle: the first direction again at +360
    theta = np.radians(np.append(dirs, dirs[0] + 360.0))
    z = np.concatenate([grid, grid[:, :1]], axis=1)
    from matplotlib.projections.polar import PolarAxes

    fig = Figure(figsize=(8, 7))
    ax = fig.add_subplot(projection="polar")
    assert isinstance(ax, PolarAxes)
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)
    if len(speeds) > 1 and len(dirs) > 1 and finite.size:
        from matplotlib.colors import TwoSlopeNorm

        lo, hi = float(np.nanmin(z)), float(np.nanmax(z))
        norm = TwoSlopeNorm(0.0, vmin=min(lo, -1e-6), vmax=max(hi, 1e-6))  # 0 in the middle
        levels = np.linspace(lo, hi, 21) if hi > lo else np.array([lo - 1.0, hi + 1.0])
        cs = ax.contourf(theta, speeds, z, levels=levels, cmap="RdYlGn", norm=norm)
        fig.colorbar(cs, ax=ax, pad=0.1, label="margin with the reserve (s)")
        if np.nanmin(z) < 0.0 < np.nanmax(z):
            ax.contour(theta, speeds, z, levels=[0.0], colors="k", linewidths=2.0)
    tt, rr = np.meshgrid(theta[:-1], speeds)
    ok = np.array([[sweep.at(i, j).feasible for j in range(len(dirs))] for i in range(len(speeds))])
    ax.scatter(tt[ok], rr[ok], s=10, c="k", marker="o", label="feasible")
    ax.scatter(tt[~ok], rr[~ok], s=18, c="k", marker="x", label="not feasible")
    ax.set_rlabel_position(22.5)
    ax.set_xlabel("direction the wind blows from (deg); radius: wind speed (m/s)")
    verdict = (
        "feasible in every swept wind"
        if ok.all()
        else "feasible in no swept wind"
        if not ok.any()
        else "black line: the feasibility boundary (margin 0)"
    )
    ax.set_title(f"{title}: margin over wind, {sweep.packs} pack(s)\n{verdict}", fontsize=10)
    ax.legend(loc="lower left", bbox_to_anchor=(-0.15, -0.12), fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    return Path(path)
