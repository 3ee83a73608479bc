"""The monitor's latched alerts, oldest first, each with its flight time."""

from __future__ import annotations

from contextlib import suppress

from rich.text import Text
from textual.app import ComposeResult
from textual.css.query import NoMatches
from textual.widgets import RichLog

from uav_energy.dashboard.config import DashboardConfig
from uav_energy.dashboard.state import Snapshot
from uav_energy.dashboard.widgets.panel import Panel

SEVERITY_STYLE = {"critical": "bold red", "warning": "bold yellow"}


class AlertsPanel(Panel):
    DEFAULT_CSS = """
    AlertsPanel { min-width: 30; }
    AlertsPanel RichLog { background: transparent; overflow-y: hidden; }
    """
    TITLE = "Alerts"

    def __init__(self, config: DashboardConfig | None = None, *, id: str | None = None) -> None:
        super().__init__(config, id=id)
        self._shown = 0

    def compose(self) -> ComposeResult:
        log = RichLog(
            wrap=True, markup=False, highlight=False, max_lines=500, auto_scroll=True, min_width=16
        )
        log.can_focus = False  # the keys (arrows, home, end) belong to the replay controls
        yield log

    def level(self, snap: Snapshot) -> str:
        if any(a.severity == "critical" for a in snap.alerts):
            return "critical"
        return "warning" if snap.alerts else "ok"

    def watch_snapshot(self, snap: Snapshot) -> None:
        super().watch_snapshot(snap)
        if not self.is_mounted:
            return
        with suppress(NoMatches):  # children not composed yet, or already removed at exit
            self._show(snap)

    def _show(self, snap: Snapshot) -> None:
        log = self.query_one(RichLog)
        alerts = snap.alerts
        if len(alerts) < self._shown:  # a replay started over
            log.clear()
            self._shown = 0
        for a in alerts[self._shown :]:
            line = Text()
            line.append(f"{a.elapsed_s:6.1f} s ", style="dim")
            line.append(f"{a.severity.upper():<8} ", style=SEVERITY_STYLE.get(a.severity, ""))
            line.append(a.message)
            log.write(line)
        self._shown = len(alerts)
        self.border_title = f"Alerts ({len(alerts)})" if alerts else "Alerts"
