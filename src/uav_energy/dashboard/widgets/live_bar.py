"""The live view's top line: the connection, the export state and the overall status."""

from __future__ import annotations

from pathlib import Path

from rich.console import RenderableType
from rich.table import Table
from rich.text import Text
from textual.reactive import reactive
from textual.widget import Widget

from uav_energy.dashboard.config import DashboardConfig
from uav_energy.dashboard.state import Snapshot
from uav_energy.dashboard.widgets.badge import badge
from uav_energy.dashboard.widgets.panel import EMPTY


class LiveBar(Widget):
    DEFAULT_CSS = """
    LiveBar { height: 1; dock: top; background: $panel; padding: 0 1; }
    """

    snapshot: reactive[Snapshot] = reactive(EMPTY)

    def __init__(
        self, title: str, config: DashboardConfig | None = None, *, id: str | None = None
    ) -> None:
        super().__init__(id=id)
        self.title = title
        self.config = config or DashboardConfig()

    def render(self) -> RenderableType:
        snap = self.snapshot
        link = snap.link
        left = Text(no_wrap=True, overflow="ellipsis")
        fresh = link.seconds_since_last_frame is not None and link.seconds_since_last_frame < 2.0
        left.append("● LIVE ", style="bold green" if fresh else "bold red")
        left.append(self.title)
        left.append("   export ", style="dim")
        if link.exporting_to:
            left.append(f"→ {Path(link.exporting_to).name}", style="bold cyan")
            left.append(f" ({link.exported})", style="dim")
        else:
            left.append("off", style="dim")
        if link.problem:
            left.append(f"   {link.problem}", style="bold red")
        grid = Table.grid(expand=True)
        grid.add_column(ratio=1, no_wrap=True)
        grid.add_column(justify="right", no_wrap=True)
        grid.add_row(left, badge(snap, self.config))
        return grid
