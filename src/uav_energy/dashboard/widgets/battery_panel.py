"""Each pack's two KiBaM wells drawn as vertical bars, the available charge y1 over its
capacity omega B and the bound charge y2 over (1 - omega) B, with the pack's role and
state of charge; beside them the model's battery current and consumed charge against the
vehicle's measurement."""

from __future__ import annotations

from rich.console import RenderableType
from rich.table import Table
from rich.text import Text

from uav_energy.dashboard.levels import num
from uav_energy.dashboard.state import Snapshot
from uav_energy.dashboard.widgets.bars import vbar_cells
from uav_energy.dashboard.widgets.panel import Panel, waiting

ROLE_SHORT = {"discharging": "dis", "charging": "chg", "idle": "idle"}
ROLE_STYLE = {"discharging": "bold green", "charging": "bold cyan", "idle": "dim"}
PACK_WIDTH = 6
"""Characters of a pack's column ('P1 dis', '██ ██' for y1 and y2); one space between packs."""


class BatteryPanel(Panel):
    DEFAULT_CSS = """
    BatteryPanel { min-width: 30; }
    """
    TITLE = "Battery"

    def level(self, snap: Snapshot) -> str:
        if snap.is_stale("battery"):
            return "stale"
        w = snap.wells
        if w is not None and w.available_charge_as and all(y1 <= 0 for y1 in w.available_charge_as):
            return "critical"
        return "ok"

    def draw(self, snap: Snapshot, width: int, height: int) -> RenderableType:
        if snap.wells is None or snap.prediction is None:
            return waiting()
        grid = Table.grid(padding=(0, 1))
        grid.add_column(no_wrap=True)
        grid.add_column(no_wrap=True, overflow="crop")
        grid.add_row(self._wells(snap, max(height, 4)), self._figures(snap))
        return grid

    def _wells(self, snap: Snapshot, height: int) -> Text:
        w = snap.wells
        assert w is not None
        omega, b = w.splitting_factor, w.capacity_as
        bar_h = max(height - 3, 1)
        columns: list[list[tuple[str, str]]] = []
        for i, (y1, y2) in enumerate(zip(w.available_charge_as, w.bound_charge_as, strict=False)):
            role = w.roles[i] if i < len(w.roles) else ""
            empty = y1 <= 0
            soc = (y1 + y2) / b if b > 0 else 0.0
            col = [
                (
                    f"P{i + 1} {'out' if empty else ROLE_SHORT.get(role, role)}"[:PACK_WIDTH],
                    "bold red" if empty else ROLE_STYLE.get(role, ""),
                ),
                (f"{100 * soc:.0f}%", "bold"),
            ]
            y1_cells = vbar_cells(y1, omega * b, bar_h)
            y2_cells = vbar_cells(y2, (1 - omega) * b, bar_h)
            for a, c in zip(y1_cells, y2_cells, strict=True):
                col.append((f"{a * 2} {c * 2}", "red" if empty else "green"))
            col.append(("y1 y2", "dim"))
            columns.append(col)
        text = Text(no_wrap=True)
        for row in range(bar_h + 3):
            if row:
                text.append("\n")
            for k, col in enumerate(columns):
                cell, style = col[row]
                text.append(cell, style=style)
                if k < len(columns) - 1:
                    text.append(" " * (PACK_WIDTH + 1 - len(cell)))
        return text

    def _figures(self, snap: Snapshot) -> Text:
        p = snap.prediction
        assert p is not None
        t = Text(no_wrap=True, overflow="crop")
        cap = p.available_charge_as + p.bound_charge_as
        bound = p.bound_charge_as / cap * p.state_of_charge if cap > 0 else 0.0
        rows = [
            ("SoC  ", f"{100 * p.state_of_charge:.1f} %", "bold"),
            # the bound well is in the SoC but cannot be drawn at once (KiBaM): at "empty"
            # the SoC is this, not 0
            ("  bound ", f"{100 * bound:.1f} % (not drawable now)", "dim"),
            ("I mod ", num(p.battery_current_a, "A"), "bold"),
            ("  meas ", num(p.measured_current_a, "A"), ""),
            ("Q mod ", num(p.consumed_model_as, "As", 0), "bold"),
            ("  meas ", num(p.consumed_measured_as, "As", 0), ""),
            ("ΔQ   ", num(p.consumed_error_as, "As", 0, signed=True), ""),
        ]
        for i, (label, value, style) in enumerate(rows):
            if i:
                t.append("\n")
            t.append(label, style="dim")
            t.append(value, style=style)
        return t
