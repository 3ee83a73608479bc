"""One PNG per vehicle (matplotlib, no pyplot state): its internal resistance and its
capacity against time with their error bars and fitted trends, and its energy per minute
of hover with the outlier flights marked. Written through the output guard."""

from __future__ import annotations

import os
import re
from pathlib import Path

from uav_energy.errors import one_line
from uav_energy.fleet.report import FleetReport, VehicleReport
from uav_energy.outputs import check_outputs, save_figure


def figure_name(vehicle_id: str) -> str:
    """A file name for a vehicle's figure: its id with anything but letters, digits, '-'
    and '_' replaced (ids are taken from logs)."""
    return "vehicle_" + (re.sub(r"[^A-Za-z0-9_-]", "_", vehicle_id) or "unknown") + ".png"


def _x(v: VehicleReport) -> tuple[list[float], str]:
    if all(f.days is not None for f in v.flights):
        return [float(f.days) for f in v.flights], "days since the first flight"  # type: ignore[arg-type]
    return [float(f.number) for f in v.flights], "flight"


def vehicle_figure(v: VehicleReport, path: str | os.PathLike[str]) -> Path:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 9))
    ax_r, ax_c, ax_h = fig.subplots(3, 1, sharex=True)
    x, xlabel = _x(v)
    per_day = xlabel.startswith("days")
    panels = (
        (
            ax_r,
            "internal resistance (mOhm)",
            1e3,
            [(f.internal_resistance_ohm, f.internal_resistance_std_ohm) for f in v.flights],
            v.resistance_per_day if per_day else v.resistance_per_flight,
        ),
        (
            ax_c,
            "capacity (As)",
            1.0,
            [(f.capacity_as, f.capacity_std_as) for f in v.flights],
            v.capacity_per_day if per_day else v.capacity_per_flight,
        ),
    )
    for ax, label, scale, figures, trend in panels:
        pts = [
            (a, value * scale, (std or 0.0) * scale)
            for a, (value, std) in zip(x, figures, strict=True)
            if value is not None
        ]
        if pts:
            ax.errorbar(
                [p[0] for p in pts],
                [p[1] for p in pts],
                yerr=[p[2] for p in pts],
                fmt="o",
                ms=4,
                capsize=3,
                label="per flight (+- 1 std)",
            )
        if trend.slope is not None and trend.intercept is not None:
            ends = [min(x), max(x)]
            ax.plot(
                ends,
                [(trend.intercept + trend.slope * e) * scale for e in ends],
                "-",
                color="tab:orange",
                label=f"trend {trend.slope * scale:+.4g} +- "
                f"{(trend.slope_std or 0.0) * scale:.2g} per {'day' if per_day else 'flight'}",
            )
        if pts:
            ax.legend(loc="best", fontsize=8)
        else:
            ax.text(0.5, 0.5, "n/a: no flight has this figure", ha="center", transform=ax.transAxes)
        ax.set_ylabel(label)
    hov = [
        (a, f.hover_energy_per_min_j, bool(f.outlier))
        for a, f in zip(x, v.flights, strict=True)
        if f.hover_energy_per_min_j is not None
    ]
    if hov:
        ax_h.plot([h[0] for h in hov], [h[1] for h in hov], "o-", ms=4, label="per flight")
        bad = [h for h in hov if h[2]]
        if bad:
            ax_h.plot([h[0] for h in bad], [h[1] for h in bad], "rx", ms=12, mew=2, label="outlier")
        ax_h.legend(loc="best", fontsize=8)
    else:
        ax_h.text(
            0.5, 0.5, "n/a: no flight has hover figures", ha="center", transform=ax_h.transAxes
        )
    ax_h.set_ylabel("hover energy (J/min)")
    ax_h.set_xlabel(xlabel)
    fig.suptitle(f"vehicle {one_line(v.vehicle_id)}: {len(v.flights)} flights")
    fig.tight_layout()
    return save_figure(fig, path, dpi=100)


def _names(report: FleetReport) -> list[str]:
    """A distinct file name per vehicle (two ids may clean up to the same name)."""
    out: list[str] = []
    for v in report.vehicles:
        name, n = figure_name(v.vehicle_id), 2
        while name in out:
            name = figure_name(v.vehicle_id).removesuffix(".png") + f"_{n}.png"
            n += 1
        out.append(name)
    return out


def write_plots(
    report: FleetReport, folder: str | os.PathLike[str], inputs: list[str]
) -> list[Path]:
    """A figure per vehicle into ``folder`` (made if missing), each through the guard."""
    d = Path(folder)
    check_outputs({}, folders={"--plot": d})
    d.mkdir(exist_ok=True)
    paths = {f"--plot ({name})": d / name for name in _names(report)}
    check_outputs(paths, inputs)
    return [vehicle_figure(v, p) for v, p in zip(report.vehicles, paths.values(), strict=True)]
