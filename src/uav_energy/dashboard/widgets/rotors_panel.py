"""Per-motor speed (rad/s and rpm), current and power, with a speed bar on which the
hover speed is marked (┃)."""

from __future__ import annotations

import math

from rich.console import RenderableType
from rich.text import Text

from uav_energy.dashboard.state import Snapshot, total_rotor_power_w
from uav_energy.dashboard.widgets.bars import hbar
from uav_energy.dashboard.widgets.panel import Panel, waiting

RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)
NUMBERS = f"{'rad/s':>5} {'rpm':>5} {'A':>5} {'W':>5}"
MEASURED = f" {'ESC A':>5}"


def _at(values: tuple[float, ...], i: int) -> float:
    return values[i] if i < len(values) else math.nan


class RotorsPanel(Panel):
    DEFAULT_CSS = """
    RotorsPanel { min-width: 30; }
    """
    TITLE = "Rotors"

    def level(self, snap: Snapshot) -> str:
        return "stale" if snap.is_stale("rotors") else "ok"

    def watch_snapshot(self, snap: Snapshot) -> None:
        super().watch_snapshot(snap)
        self.border_subtitle = "[b reverse yellow] STALE [/]" if snap.is_stale("rotors") else ""

    def draw(self, snap: Snapshot, width: int, height: int) -> RenderableType:
        m = snap.motors
        if m is None or not m.speeds_rad_s:
            return waiting("no rotor data yet")
        p = snap.prediction
        if p is not None and p.load_source == "current only" and not any(m.speeds_rad_s):
            return waiting("no rotor speeds: the measured current drives the packs")
        hover = m.hover_speed_rad_s
        top = max([*m.speeds_rad_s, 0.0])
        full = max(1.4 * hover if math.isfinite(hover) else 0.0, 1.05 * top, 1.0)
        measured = any(math.isfinite(x) for x in m.measured_currents_a)
        show_measured = measured and width >= 3 + len(NUMBERS) + len(MEASURED) + 12
        numbers_w = len(NUMBERS) + (len(MEASURED) if show_measured else 0)
        bar_w = max(width - 4 - numbers_w, 3)
        stale = snap.is_stale("rotors")
        out = Text(no_wrap=True, overflow="crop")
        out.append("   " + NUMBERS + (MEASURED if show_measured else "") + " ", style="dim")
        out.append("speed"[:bar_w], style="dim")
        for i, v in enumerate(m.speeds_rad_s):
            cur, pw = _at(m.currents_a, i), _at(m.powers_w, i)
            out.append("\n")
            out.append(f"M{i + 1} ", style="bold")
            out.append(
                f"{v:5.0f} {v * RPM_PER_RAD_S:5.0f} {cur:5.1f} {pw:5.0f}",
                style="grey50" if stale else "",
            )
            if show_measured:
                meas = _at(m.measured_currents_a, i)
                out.append(f" {meas:5.1f}" if math.isfinite(meas) else "     -", style="dim")
            out.append(" ")
            out.append_text(hbar(v, full, bar_w, style="grey50" if stale else "cyan", marker=hover))
        if height > len(m.speeds_rad_s) + 1:
            out.append("\n")
            out.append("hover ", style="dim")
            out.append("┃ ", style="bold magenta")
            if math.isfinite(hover):
                out.append(f"{hover:.0f} rad/s {hover * RPM_PER_RAD_S:.0f} rpm", style="magenta")
            else:
                out.append("n/a (cannot hover)", style="red")
            out.append(f" · {total_rotor_power_w(m):.0f} W", style="bold")
        return out
