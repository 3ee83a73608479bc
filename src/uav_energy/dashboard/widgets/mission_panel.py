"""The mission's waypoints with the current leg highlighted, the point of no return on the
rest of the route (:mod:`uav_energy.dashboard.no_return`), and what the rest of the mission
will take (time, energy, charge) according to the monitor."""

from __future__ import annotations

from rich.console import RenderableType
from rich.text import Text

from uav_energy.dashboard import no_return as nr
from uav_energy.dashboard.levels import age, clock, num
from uav_energy.dashboard.state import NS, Snapshot
from uav_energy.dashboard.widgets.panel import Panel, waiting

PNR_MARK = "⚑"
OLD_AFTER_S = 5.0
"""A point of no return older than this (source time) says its age."""


def leg_place(info: nr.NoReturn) -> str:
    """Where on its leg the point lies: "42%" of the leg flown, or "hold 40%" spent."""
    s = info.leg_progress or 0.0
    return f"{100 * min(s, 1.0):.0f}%" if s <= 1.0 else f"hold {100 * (s - 1):.0f}%"


def distance(metres: float) -> str:
    return f"{metres:.0f} m" if metres < 1000.0 else f"{metres / 1000.0:.1f} km"


def no_return_line(snap: Snapshot, warning_s: float) -> Text:
    """The point of no return in one line (n/a and why when there is none to show)."""
    info = snap.no_return
    t = Text(no_wrap=True, overflow="ellipsis")
    if info is None:
        t.append("no return ", style="dim")
        t.append("n/a: not priced yet (needs a position and home)", style="dim")
        return t
    if info.status == nr.AHEAD:
        ahead = info.time_ahead_s or 0.0
        t.append(f"{PNR_MARK} no return ", style="bold magenta")
        t.append(f"wp {(info.waypoint_index or 0) + 1}", style="bold")
        t.append(f" · {distance(info.distance_ahead_m or 0.0)} · ")
        t.append(clock(ahead), style="bold yellow" if ahead < warning_s else "bold")
    elif info.status == nr.PASSED:
        t.append(f"{PNR_MARK} no return PASSED", style="bold reverse red")
        t.append(" home out of reach with the reserve", style="red")
    elif info.status == nr.NONE:
        t.append("no return ", style="dim")
        t.append("none: home in reach from all the rest", style="green")
    else:
        t.append("no return ", style="dim")
        t.append(f"n/a: {info.reason}", style="dim")
    if info.status != nr.NOT_AVAILABLE and info.reason:
        t.append(f" ({info.reason})", style="dim")
    if snap.now_ns is not None and (snap.now_ns - info.time_ns) / NS > OLD_AFTER_S:
        t.append(f" [{age((snap.now_ns - info.time_ns) / NS)} old]", style="yellow")
    return t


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
        info = snap.no_return
        pnr = info.waypoint_index if info is not None and info.status == nr.AHEAD else None
        t = Text(no_wrap=True, overflow="crop")
        t.append(f"{snap.mission_name or 'mission'} ", style="bold")
        t.append(f"wp {k + 1}/{n} ", style="bold cyan")
        t.append("hovering at" if snap.hovering else "flying to", style="dim")
        t.append("\n")
        t.append_text(no_return_line(snap, self.config.warning_margin_s))
        rows = max(height - 2, 1)
        first = min(max(k - 1, 0), max(n - rows, 0))
        for i in range(first, min(first + rows, n)):
            wp = wps[i]
            x, y, z = wp.position_m
            mark = "✓" if i < k else ("▶" if i == k else (PNR_MARK if i == pnr else " "))
            line = f"{mark}{i + 1:>3} ({x:5.0f},{y:5.0f},{z:4.0f}) m"
            if wp.hold_s:
                line += f" hold {wp.hold_s:.0f} s"
            if wp.comm_power_w:
                line += f" P_U {wp.comm_power_w:.0f} W"
            t.append("\n")
            if i == k:
                if i == pnr and info is not None:
                    line += f" {PNR_MARK} {leg_place(info)}"
                t.append(f"{line:<{width}}", style="bold reverse cyan")
                continue
            if i != pnr:
                t.append(line, style="dim" if i < k else "")
                continue
            assert info is not None
            t.append(line[0], style="bold magenta")
            t.append(line[1:])
            t.append(f" {PNR_MARK} {leg_place(info)}", style="bold magenta")
        return t
