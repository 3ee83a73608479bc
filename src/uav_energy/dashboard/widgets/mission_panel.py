"""The mission's waypoints with the current leg highlighted, and what the rest of it will
take (time, energy, charge) according to the monitor."""

from __future__ import annotations

from rich.console import RenderableType
from rich.text import Text

from uav_energy.dashboard.levels import clock, num
from uav_energy.dashboard.state import Snapshot
from uav_energy.dashboard.widgets.panel import Panel, waiting


class MissionPanel(Panel):
    DEFAULT_CSS = """
    MissionPanel { min-width: 30; }
    """
    TITLE = "Mission"

    def level(self, snap: Snapshot) -> str:
        p = snap.prediction
        if p is None or p.mission_feasible is None:
            return "unknown"
        return "ok" if p.mission_feasible else "critical"

    def watch_snapshot(self, snap: Snapshot) -> None:
        super().watch_snapshot(snap)
        p = snap.prediction
        if p is None or p.mission_remaining_time_s is None:
            self.border_subtitle = ""
            return
        energy = p.mission_remaining_energy_j
        self.border_subtitle = (
            f"left {clock(p.mission_remaining_time_s)} · "
            f"{num(None if energy is None else energy / 1000, 'kJ', 0)} · "
            f"{num(p.mission_remaining_charge_as, 'As', 0)}"
        )

    def draw(self, snap: Snapshot, width: int, height: int) -> RenderableType:
        wps = snap.waypoints
        if not wps:
            return waiting("no mission (none given, none downloaded yet)")
        n = len(wps)
        k = min(max(snap.target_index, 0), n - 1)
        t = Text(no_wrap=True, overflow="crop")
        t.append(f"{snap.mission_name or 'mission'} ", style="bold")
        t.append(f"wp {k + 1}/{n} ", style="bold cyan")
        t.append("hovering at" if snap.hovering else "flying to", style="dim")
        rows = max(height - 1, 1)
        first = min(max(k - 1, 0), max(n - rows, 0))
        for i in range(first, min(first + rows, n)):
            wp = wps[i]
            x, y, z = wp.position_m
            mark = "✓" if i < k else ("▶" if i == k else " ")
            line = f"{mark}{i + 1:>3} ({x:5.0f},{y:5.0f},{z:4.0f}) m"
            if wp.hold_s:
                line += f" hold {wp.hold_s:.0f} s"
            if wp.comm_power_w:
                line += f" P_U {wp.comm_power_w:.0f} W"
            t.append("\n")
            if i == k:
                t.append(f"{line:<{width}}", style="bold reverse cyan")
            else:
                t.append(line, style="dim" if i < k else "")
        return t
