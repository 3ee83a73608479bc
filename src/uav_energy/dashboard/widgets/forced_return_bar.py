"""One line under the top bar, in the replay and the live view alike: the time until the
safe-return check forces the return, as a bar over the remaining flight time.

The bar is the remaining flight time (to empty); the filled part is the time until the
forced return, the dotted rest what the return needs with its factor and margin (PX4's
``safe_time_estimate``). Its colour is :func:`~uav_energy.dashboard.levels.return_level`;
"RETURN NOW" once the monitor latched it; grey with STALE while inputs are stale; n/a and why when the monitor has no return
estimate or no remaining time. Every figure is the monitor's (``return_margin_s``,
``remaining_flight_time_s``, ``return_time_s``)."""

from __future__ import annotations

from rich.console import RenderableType
from rich.text import Text
from textual.reactive import reactive
from textual.widget import Widget

from uav_energy.dashboard.config import DashboardConfig
from uav_energy.dashboard.levels import COLOUR, CRITICAL, UNKNOWN, clock, forced_return
from uav_energy.dashboard.state import Snapshot
from uav_energy.dashboard.widgets.bars import hbar
from uav_energy.dashboard.widgets.panel import EMPTY

LABEL = "forced return in "
MIN_BAR = 8


class ForcedReturnBar(Widget):
    DEFAULT_CSS = """
    ForcedReturnBar { height: 1; padding: 0 1; }
    """

    snapshot: reactive[Snapshot] = reactive(EMPTY)

    def __init__(self, config: DashboardConfig | None = None, *, id: str | None = None) -> None:
        super().__init__(id=id)
        self.config = config or DashboardConfig()

    def render(self) -> RenderableType:
        return self.line(self.snapshot, max(self.content_size.width, 1))

    def line(self, snap: Snapshot, width: int) -> Text:
        """The line at ``width`` cells: label, figure, bar, then what the bar is made of."""
        p = snap.prediction
        fr = forced_return(p, self.config)
        stale = snap.any_stale
        colour = COLOUR[UNKNOWN if stale else fr.level]
        t = Text(no_wrap=True, overflow="ellipsis")
        if p is not None and p.return_now:
            t.append("RETURN NOW", style="bold reverse red")
            t.append(" ")
        t.append(LABEL, style="dim")
        if fr.in_s is None or fr.remaining_s is None or fr.safe_return_s is None:
            t.append(f"n/a: {fr.why}", style="dim")
            return t
        t.append(clock(fr.in_s), style=f"bold {colour}")
        if stale:  # as the remaining time's digits: grey while the inputs are stale
            t.append(" STALE", style="bold yellow")
        t.append(" ")
        tail = Text(no_wrap=True)
        tail.append(f" of {clock(fr.remaining_s)} left; return ", style="dim")
        tail.append(clock(fr.return_time_s))
        tail.append(f", with factor and margin {clock(fr.safe_return_s)}", style="dim")
        room = width - t.cell_len - tail.cell_len
        if room < MIN_BAR:  # narrow: the figures matter more than the bar
            tail = Text(f" of {clock(fr.remaining_s)}; return {clock(fr.safe_return_s)}")
            tail.stylize("dim")
            room = width - t.cell_len - tail.cell_len
        if room >= MIN_BAR:
            style = f"bold {colour}" if fr.level == CRITICAL else colour
            t.append_text(hbar(max(fr.in_s, 0.0), fr.remaining_s, room, style=style))
        t.append_text(tail)
        return t
