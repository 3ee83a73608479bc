"""The recent past as sparklines: total rotor power, predicted remaining flight time and
state of charge over the last predictions (the buffer's bounded history)."""

from __future__ import annotations

from collections.abc import Sequence
from contextlib import suppress

from rich.text import Text
from textual.app import ComposeResult
from textual.containers import Horizontal
from textual.css.query import NoMatches
from textual.widgets import Sparkline, Static

from uav_energy.dashboard.levels import clock
from uav_energy.dashboard.state import Snapshot
from uav_energy.dashboard.widgets.panel import Panel

SERIES = (
    ("power", "rotor power", "W"),
    ("remaining", "remaining", "s"),
    ("soc", "state of charge", "%"),
)


def _mean(values: Sequence[float]) -> float:
    return sum(values) / len(values) if values else 0.0


class PlotsPanel(Panel):
    DEFAULT_CSS = """
    PlotsPanel .plot-row { height: 1fr; min-height: 1; }
    PlotsPanel .plot-label { width: 20; height: 100%; }
    PlotsPanel Sparkline { width: 1fr; height: 100%; }
    PlotsPanel #spark-power > .sparkline--max-color { color: $warning; }
    PlotsPanel #spark-power > .sparkline--min-color { color: $warning 40%; }
    PlotsPanel #spark-remaining > .sparkline--max-color { color: $success; }
    PlotsPanel #spark-remaining > .sparkline--min-color { color: $error 70%; }
    PlotsPanel #spark-soc > .sparkline--max-color { color: $accent; }
    PlotsPanel #spark-soc > .sparkline--min-color { color: $accent 40%; }
    """
    TITLE = "History"

    def compose(self) -> ComposeResult:
        for key, label, _unit in SERIES:
            with Horizontal(classes="plot-row"):
                yield Static(Text(label, style="dim"), id=f"label-{key}", classes="plot-label")
                yield Sparkline([], id=f"spark-{key}", summary_function=_mean)

    def watch_snapshot(self, snap: Snapshot) -> None:
        super().watch_snapshot(snap)
        if not self.is_mounted:
            return
        with suppress(NoMatches):  # children not composed yet, or already removed at exit
            self._show(snap)

    def _show(self, snap: Snapshot) -> None:
        h = snap.history
        values = {"power": h.power_w, "remaining": h.remaining_s, "soc": h.state_of_charge}
        n = max(len(h.power_w), 1)
        self.border_subtitle = f"last {n} predictions"
        for key, label, unit in SERIES:
            data = values[key]
            self.query_one(f"#spark-{key}", Sparkline).data = list(data)
            text = Text(no_wrap=True, overflow="crop")
            text.append(label, style="dim")
            text.append("\n")
            if not data:
                text.append("-", style="dim")
            elif key == "remaining":
                text.append(clock(data[-1]), style="bold")
                text.append(f"  min {clock(min(data))}", style="dim")
            else:
                text.append(
                    f"{data[-1]:.0f} {unit}" if key == "power" else f"{data[-1]:.1f} {unit}",
                    style="bold",
                )
                text.append(f"  {min(data):.0f}..{max(data):.0f}", style="dim")
            self.query_one(f"#label-{key}", Static).update(text, layout=False)
