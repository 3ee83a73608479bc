"""Figs. 1-5 of the paper as PNG files, from the vectorised sweeps (matplotlib, Agg)."""

from __future__ import annotations

from pathlib import Path

from uav_energy.model.motor import Variant
from uav_energy.model.params import PHANTOM2_E300, VehicleParams
from uav_energy.outputs import OutputError, save_figure
from uav_energy.paper import sweeps
from uav_energy.paper.experiment import PAPER_EXPERIMENT, Experiment


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _twin(plt, x, left, right, xlabel, left_label, right_label, title):
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax2 = ax.twinx()
    for label, y, style in left:
        ax.plot(x, y, style, label=label)
    for label, y, style in right:
        ax2.plot(x, y, style, label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(left_label)
    ax2.set_ylabel(right_label)
    ax.set_title(title)
    lines = ax.get_lines() + ax2.get_lines()
    ax.legend(lines, [ln.get_label() for ln in lines], fontsize=8, loc="best")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig


FIGURE_NAMES = (
    "fig1_rotor_speed.png",
    "fig2_distance.png",
    "fig3_wind.png",
    "fig4_dlc.png",
    "fig5_gamma.png",
)
"""The files :func:`write_figures` writes, in its folder."""


STYLES = (
    {"color": "tab:blue", "ls": "-", "marker": "o"},
    {"color": "tab:orange", "ls": "--", "marker": "s"},
    {"color": "tab:green", "ls": "-.", "marker": "^"},
    {"color": "tab:red", "ls": ":", "marker": "D"},
)
"""Colour, line and marker together: curves stay apart in grey print and for colour-blind
readers."""


def _stacked(plt, x, top, bottom, xlabel, top_label, bottom_label, title):
    """Two panels over one x axis (each quantity on its own axes, so curves of different
    units never lie on top of each other); ``top``/``bottom`` are (label, y) lists."""
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 6.5), sharex=True)
    every = max(len(x) // 12, 1)
    for ax, series, ylabel in ((ax1, top, top_label), (ax2, bottom, bottom_label)):
        for (label, y), style in zip(series, STYLES, strict=False):
            ax.plot(x, y, label=label, markevery=every, markersize=4, lw=1.4, **style)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    ax2.set_xlabel(xlabel)
    ax1.set_title(title)
    fig.tight_layout()
    return fig


def write_figures(
    out_dir: str | Path,
    vehicle: VehicleParams = PHANTOM2_E300,
    experiment: Experiment = PAPER_EXPERIMENT,
    variant: Variant = "corrected",
) -> list[Path]:
    """Write fig1..fig5 PNGs into ``out_dir``; returns their paths."""
    plt = _pyplot()
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{out}: cannot make the figures' folder: {exc.strerror}") from None
    paths: list[Path] = []

    def save(fig, name: str) -> None:
        p = out / name
        save_figure(fig, p, dpi=110)  # written beside, renamed into place when complete
        plt.close(fig)
        paths.append(p)

    f1 = sweeps.fig1_rotor_speed(vehicle, experiment, variant=variant)
    save(
        _stacked(
            plt,
            f1.x,
            [("tau_14", f1.series["travel_time_s"])],
            [("E_trav", f1.series["travel_energy_j"] / 1e3)],
            "rotor speed v (rad/s)",
            "travel time tau_14 (s)",
            "travel energy E_trav (kJ)",
            f"Fig. 1: travel time and energy vs rotor speed ({variant})",
        ),
        "fig1_rotor_speed.png",
    )

    f2 = sweeps.fig2_distance(vehicle, experiment, variant=variant)
    left = [
        (f"tau_14 along {a}", f2.series[f"travel_time_{a}_s"], s)
        for a, s in zip(sweeps.AXES, ("b-", "g-", "k-"), strict=True)
    ]
    right = [
        (f"E_trav along {a}", f2.series[f"travel_energy_{a}_j"] / 1e3, s)
        for a, s in zip(sweeps.AXES, ("b--", "g--", "k--"), strict=True)
    ]
    save(
        _twin(
            plt,
            f2.x,
            left,
            right,
            "distance travelled from w_I (m)",
            "travel time tau_14 (s)",
            "travel energy E_trav (kJ)",
            f"Fig. 2: travel time and energy vs distance ({variant})",
        ),
        "fig2_distance.png",
    )

    f3 = sweeps.fig3_wind(vehicle, experiment, variant=variant)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for axis, style in zip(sweeps.AXES, ("b-", "g--", "k-"), strict=True):
        ax.plot(
            f3[axis].x, f3[axis].series["hover_energy_j"] / 1e3, style, label=f"F_w along {axis}"
        )
    ax.set_xlabel("wind force F_w (N)")
    ax.set_ylabel(f"hover energy E_hov over {experiment.hover_duration_s:g} s (kJ)")
    ax.set_title(f"Fig. 3: hover energy vs wind force, within max thrust ({variant})")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    save(fig, "fig3_wind.png")

    f4 = sweeps.fig4_dlc(vehicle, experiment, variant=variant)
    powers = [k.split("_")[2] for k in f4.series if k.startswith("harvested_energy")]
    fig = _stacked(
        plt,
        f4.x / 1e3,
        [(f"P_s = {p[:-1]} W", f4.series[f"harvested_energy_{p}_j"] / 1e3) for p in powers],
        [(f"P_s = {p[:-1]} W", f4.series[f"efficiency_{p}"]) for p in powers],
        "distance DLC source - UAV (km)",
        f"harvested energy E_harv over {experiment.hover_duration_s:g} s (kJ)",
        "efficiency zeta = P0/P_s",
        f"Fig. 4: harvested energy and efficiency vs distance ({variant})",
    )
    fig.axes[1].annotate(
        "zeta hardly depends on P_s (the curves lie close: see the markers)\n"
        "until the receiver saturates at P_ch (500 W, nearest the source)",
        xy=(0.98, 0.6),
        xycoords="axes fraction",
        ha="right",
        fontsize=8,
        color="0.3",
    )
    save(fig, "fig4_dlc.png")

    f5 = sweeps.fig5_gamma(vehicle, experiment, variant=variant)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    labels = {
        "gamma_travel": "travel",
        "gamma_hover_comm": "hover + comm",
        "gamma_total": "travel + hover + comm",
        "gamma_total_with_wpt": "travel + hover + comm, with WPT",
        "gamma_wpt_charging_pack": "second pack, charged by WPT",
    }
    for key, label in labels.items():
        ax.plot(f5.x, 100 * f5.series[key], label=label)
    ax.axhline(0.0, color="grey", lw=0.5)
    ax.set_xlabel("battery size B (As)")
    ax.set_ylabel("consumed/harvested ratio gamma (%)")
    ax.set_title(f"Fig. 5: gamma vs battery size ({variant})")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    save(fig, "fig5_gamma.png")
    return paths
