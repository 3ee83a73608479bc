"""The replay's top line: play state and speed, the position bar, the position in the log
and the overall status."""

from __future__ import annotations

from contextlib import suppress

from rich.text import Text
from textual.app import ComposeResult
from textual.containers import Horizontal
from textual.css.query import NoMatches
from textual.reactive import reactive
from textual.widgets import ProgressBar, Static

from uav_energy.dashboard.config import DashboardConfig
from uav_energy.dashboard.levels import clock
from uav_energy.dashboard.state import Snapshot
from uav_energy.dashboard.widgets.badge import badge
from uav_energy.dashboard.widgets.panel import EMPTY, update_static


def speed_text(speed: float) -> str:
    return f"{speed:g}x"


class PlaybackBar(Horizontal):
    DEFAULT_CSS = """
    PlaybackBar { height: 1; dock: top; background: $panel; }
    PlaybackBar #play-state { width: auto; padding: 0 1; }
    PlaybackBar ProgressBar { width: 1fr; padding: 0 1; }
    PlaybackBar ProgressBar Bar { width: 1fr; }
    PlaybackBar #play-time { width: auto; padding: 0 1; }
    PlaybackBar #badge { width: auto; }
    """

    snapshot: reactive[Snapshot] = reactive(EMPTY)

    def __init__(
        self, title: str, config: DashboardConfig | None = None, *, id: str | None = None
    ) -> None:
        super().__init__(id=id)
        self.title = title
        self.config = config or DashboardConfig()

    def compose(self) -> ComposeResult:
        yield Static(Text(self.title), id="play-state")
        yield ProgressBar(total=1.0, show_eta=False, show_percentage=False, id="position")
        yield Static("", id="play-time")
        yield Static(badge(EMPTY, self.config), id="badge")

    def watch_snapshot(self, snap: Snapshot) -> None:
        if not self.is_mounted:
            return
        with suppress(NoMatches):  # children not composed yet, or already removed at exit
            self._show(snap)

    def _show(self, snap: Snapshot) -> None:
        pb = snap.playback
        state = Text()
        if pb is None:
            state.append(self.title)
        else:
            if pb.seeking_to_s is not None:
                state.append("⏩ SEEK ", style="bold cyan")
            elif pb.finished:
                state.append("■ END ", style="bold")
            elif pb.paused:
                state.append("❚❚ PAUSED ", style="bold yellow")
            else:
                state.append("▶ PLAY ", style="bold green")
            state.append(speed_text(pb.speed), style="bold")
            state.append(f"  {self.title}", style="dim")
        update_static(self.query_one("#play-state", Static), state)
        bar = self.query_one("#position", ProgressBar)
        time_text = Text()
        if pb is not None:
            span = max(pb.end_s - pb.start_s, 1e-9)
            bar.update(total=span, progress=min(max(pb.position_s - pb.start_s, 0.0), span))
            time_text.append(f"{clock(pb.position_s)} / {clock(pb.end_s)}", style="bold")
            if pb.seeking_to_s is not None:
                time_text.append(f" → {clock(pb.seeking_to_s)}", style="cyan")
        update_static(self.query_one("#play-time", Static), time_text)
        update_static(self.query_one("#badge", Static), badge(snap, self.config))
