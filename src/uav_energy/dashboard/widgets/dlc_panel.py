"""Distant laser charging: distance to the source, harvested power, and what the rest of
the mission needs from the source (power, charging time, how far it may be)."""

from __future__ import annotations

import math

from rich.console import RenderableType
from rich.text import Text

from uav_energy.dashboard.levels import num, seconds
from uav_energy.dashboard.state import Snapshot
from uav_energy.dashboard.widgets.panel import Panel, waiting


class DlcPanel(Panel):
    DEFAULT_CSS = """
    DlcPanel { min-width: 28; }
    """
    TITLE = "DLC"

    def level(self, snap: Snapshot) -> str:
        p = snap.prediction
        if p is None or p.dlc_distance_m is None:
            return "unknown"
        return "warning" if p.dlc_required_source_power_feasible is False else "ok"

    def draw(self, snap: Snapshot, width: int, height: int) -> RenderableType:
        p = snap.prediction
        if p is None:
            return waiting()
        if p.dlc_distance_m is None:
            return waiting("no laser source in this mission")
        t = Text(no_wrap=True, overflow="crop")
        rows = [
            ("distance", num(p.dlc_distance_m, "m")),
            ("harvested", num(p.dlc_harvested_power_w, "W")),
            ("source needs", num(p.dlc_required_source_power_w, "W")),
            ("charge time", seconds(p.dlc_charging_time_needed_s)),
            (
                "max distance",
                "unlimited"
                if p.dlc_max_source_distance_m is not None
                and math.isinf(p.dlc_max_source_distance_m)
                else num(p.dlc_max_source_distance_m, "m"),
            ),
        ]
        for i, (label, value) in enumerate(rows):
            if i:
                t.append("\n")
            t.append(f"{label:<13}", style="dim")
            t.append(value, style="bold")
        if height > len(rows):
            t.append("\n")
            if p.dlc_required_source_power_feasible is False:
                t.append("above the DLC2 bound", style="bold yellow")
            elif p.dlc_required_source_power_w == 0.0:
                t.append("no charging needed", style="green")
        return t
