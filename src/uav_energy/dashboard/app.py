"""The dashboard apps and the two entry points the commands call.

The app is thin: it lays out the panels, starts the feed (replay player or live feed) in a
thread worker, samples the feed's :class:`StateBuffer` with ``set_interval`` at
``DashboardConfig.refresh_hz`` and assigns the snapshot to every panel's reactive
``snapshot``. Keys call the feed's control methods. The worker reports its end with a
:class:`DashboardApp.FeedEnded` message (``post_message`` is thread-safe). A second thread
worker computes the point of no return (:class:`~.no_return.NoReturnWatch`, at most once a
second) from what the feed leaves in the buffer, so neither the ingest nor the screen waits.
"""

from __future__ import annotations

import argparse
import asyncio
import signal
import sys
import threading
from contextlib import suppress
from pathlib import Path
from typing import Any, ClassVar

from textual import work
from textual.app import App, ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Container
from textual.message import Message
from textual.widget import Widget
from textual.widgets import Footer

from uav_energy.dashboard.config import DashboardConfig
from uav_energy.dashboard.live_feed import LiveFeed
from uav_energy.dashboard.no_return import NoReturnWatch
from uav_energy.dashboard.replay_player import ReplayPlayer
from uav_energy.dashboard.state import Snapshot, StateBuffer, StateSource
from uav_energy.dashboard.widgets import (
    AlertsPanel,
    BatteryPanel,
    DlcPanel,
    ForcedReturnBar,
    HelpScreen,
    LinkPanel,
    LiveBar,
    MissionPanel,
    ModelPanel,
    Panel,
    PlaybackBar,
    PlotsPanel,
    PredictionsPanel,
    RotorsPanel,
)
from uav_energy.errors import one_line
from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.sources.factory import LiveSpec

FEED_JOIN_TIMEOUT_S = 5.0
SEEK_PANEL_EVERY = 5
"""While a replay seeks, the panels are refreshed on every 5th tick only (the bar on each):
the worker then gets the CPU to reach the target sooner."""
COMMON_BINDINGS: list[BindingType] = [
    Binding("question_mark", "help", "Help", key_display="?"),
    Binding("q", "quit", "Quit"),
]
SPEED = Binding.Group("Speed", compact=True)
SEEK = Binding.Group("Seek 10 s", compact=True)
ENDS = Binding.Group("Start/End", compact=False)


class DashboardApp(App[int]):
    """The panels over one state source; ``feed`` (if any) runs in a worker thread."""

    CSS = """
    Screen { background: $background; }
    #panels {
        layout: grid;
        grid-size: 4 3;
        grid-columns: 5fr 1.5fr 4.5fr 4fr;
        grid-rows: 9fr 8fr 10fr;
        grid-gutter: 0 0;
    }
    #rotors, #mission, #plots { column-span: 2; }
    """
    ENABLE_COMMAND_PALETTE = False
    HELP_KEYS: ClassVar[list[tuple[str, str]]] = [("?", "this help"), ("q", "quit")]

    class FeedEnded(Message):
        """The ingest worker returned (a replay's feed only returns when stopped)."""

        def __init__(self, error: BaseException | None = None) -> None:
            super().__init__()
            self.error = error

    def __init__(
        self,
        state: StateSource,
        feed: Any = None,
        *,
        config: DashboardConfig | None = None,
        title: str = "uav-energy",
    ) -> None:
        super().__init__()
        self.state = state
        self.feed = feed
        self.config = config or DashboardConfig()
        self.title = f"uav-energy: {title}"
        self.source_title = title
        self.refreshes = 0
        """Screen refreshes that showed a new state (for tests and measurements)."""
        self.ticks = 0
        """Refresh timer ticks."""
        self.feed_done = threading.Event()
        self.feed_error: BaseException | None = None
        self._last: Snapshot | None = None
        self._targets: list[Any] = []
        self._bar: Any = None
        self.no_return = NoReturnWatch(state) if isinstance(state, StateBuffer) else None
        """Computes the point of no return in a worker of its own (:mod:`.no_return`)."""

    # --- layout ------------------------------------------------------------------------------
    def top_bar(self) -> Widget:
        return LiveBar(self.source_title, self.config, id="bar")

    def compose(self) -> ComposeResult:
        c = self.config
        yield self.top_bar()
        yield ForcedReturnBar(c, id="forced-return")
        with Container(id="panels"):
            yield PredictionsPanel(c, id="predictions")
            yield RotorsPanel(c, id="rotors")
            yield LinkPanel(c, id="link")
            yield BatteryPanel(c, id="battery")
            yield MissionPanel(c, id="mission")
            yield DlcPanel(c, id="dlc")
            yield PlotsPanel(c, id="plots")
            yield ModelPanel(c, id="model")
            yield AlertsPanel(c, id="alerts")
        yield Footer(compact=True)

    def on_mount(self) -> None:
        self._bar = self.query_one("#bar")
        self._targets = [*self.query(Panel), self._bar, self.query_one(ForcedReturnBar)]
        self.set_interval(1.0 / self.config.refresh_hz, self.refresh_state)
        self.refresh_state()
        # SIGTERM quits like q does (the worker then finishes an export's file)
        with suppress(NotImplementedError, RuntimeError, ValueError):
            asyncio.get_running_loop().add_signal_handler(signal.SIGTERM, self.exit, 143)
        if self.feed is not None:
            self.run_feed()
            if self.no_return is not None:
                self.run_no_return()

    def on_unmount(self) -> None:
        self.stop_feed()
        if self.no_return is not None:
            self.no_return.stop()
        with suppress(NotImplementedError, RuntimeError, ValueError):
            asyncio.get_running_loop().remove_signal_handler(signal.SIGTERM)

    # --- the worker and the refresh ----------------------------------------------------------
    @work(thread=True, exclusive=True, name="ingest", exit_on_error=False)
    def run_feed(self) -> None:
        error: BaseException | None = None
        try:
            self.feed.run()
        except Exception as err:
            error = err
        finally:
            self.feed_done.set()
        self.post_message(self.FeedEnded(error))

    @work(thread=True, group="no-return", name="no-return", exit_on_error=False)
    def run_no_return(self) -> None:
        """The point of no return, off the ingest and the UI thread (at most once a second)."""
        if self.no_return is None:
            return
        try:
            self.no_return.run()
        except Exception as err:  # a bug must not pass unseen: say so on the screen
            self.call_from_thread(
                self.notify, f"point of no return stopped: {err}", severity="error", timeout=30
            )

    def stop_feed(self) -> None:
        if self.feed is not None:
            self.feed.stop()

    def on_dashboard_app_feed_ended(self, message: FeedEnded) -> None:
        if message.error is not None:
            self.feed_error = message.error
            self.notify(f"ingest stopped: {message.error}", severity="error", timeout=30)

    def refresh_state(self) -> None:
        """Sample the latest state and hand it to the panels (the refresh timer calls this)."""
        self.ticks += 1
        snap = self.state.snapshot()
        if snap is self._last:
            return
        seeking = snap.playback is not None and snap.playback.seeking_to_s is not None
        if seeking and self.ticks % SEEK_PANEL_EVERY:
            self._bar.snapshot = snap  # while seeking the position matters; panels catch up
            return
        self._last = snap
        self.refreshes += 1
        for target in self._targets:
            target.snapshot = snap

    # --- keys --------------------------------------------------------------------------------
    def action_help(self) -> None:
        if not isinstance(self.screen, HelpScreen):
            self.push_screen(HelpScreen(self.HELP_KEYS))

    async def action_quit(self) -> None:
        self.stop_feed()
        self.exit(0)


class ReplayDashboard(DashboardApp):
    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("space", "toggle_pause", "Pause/Play", priority=True),
        Binding(
            "plus,equals_sign", "faster", "Faster", key_display="+", group=SPEED, priority=True
        ),
        Binding("minus", "slower", "Slower", key_display="-", group=SPEED, priority=True),
        Binding("left", "seek_back", "Back 10 s", key_display="←", group=SEEK, priority=True),
        Binding(
            "right", "seek_forward", "Forward 10 s", key_display="→", group=SEEK, priority=True
        ),
        Binding("home", "seek_start", "Start", group=ENDS, priority=True),
        Binding("end", "seek_end", "End", group=ENDS, priority=True),
        *COMMON_BINDINGS,
    ]
    HELP_KEYS: ClassVar[list[tuple[str, str]]] = [
        ("space", "pause / resume the replay"),
        ("+ / -", "faster / slower (0.25x .. 100x)"),
        ("← / →", "seek back / forward 10 s (the log is re-run up to there)"),
        ("home / end", "go to the start / the end"),
        *DashboardApp.HELP_KEYS,
    ]
    feed: ReplayPlayer | None

    def top_bar(self) -> Widget:
        return PlaybackBar(self.source_title, self.config, id="bar")

    def _control(self, name: str, *args: float) -> None:
        if self.feed is not None:
            getattr(self.feed, name)(*args)
            self.refresh_state()

    def action_toggle_pause(self) -> None:
        self._control("toggle_pause")

    def action_faster(self) -> None:
        self._control("faster")

    def action_slower(self) -> None:
        self._control("slower")

    def action_seek_back(self) -> None:
        self._control("seek_by", -self.config.seek_step_s)

    def action_seek_forward(self) -> None:
        self._control("seek_by", self.config.seek_step_s)

    def action_seek_start(self) -> None:
        self._control("seek_start")

    def action_seek_end(self) -> None:
        self._control("seek_end")


class LiveDashboard(DashboardApp):
    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("e", "toggle_export", "Export on/off"),
        *COMMON_BINDINGS,
    ]
    HELP_KEYS: ClassVar[list[tuple[str, str]]] = [
        (
            "e",
            "start / stop exporting predictions to MCAP (--export FILE, else a timestamped file)",
        ),
        *DashboardApp.HELP_KEYS,
    ]
    feed: LiveFeed | None

    def action_toggle_export(self) -> None:
        if self.feed is None:
            return
        self.feed.toggle_export()
        self.notify("export starting" if self.feed.export_wanted else "export finished", timeout=3)


# --- entry points (called by commands/replay_cmd.py and live_cmd.py) --------------------------
def run_app(app: DashboardApp) -> int:
    """Run ``app`` in this terminal; wait for its worker to finish its files; exit code."""
    code = app.run()
    app.stop_feed()
    if app.feed is not None:
        app.feed_done.wait(FEED_JOIN_TIMEOUT_S)
    if app.feed_error is not None:
        print(
            one_line(f"uav-energy: the dashboard's ingest stopped: {app.feed_error}"),
            file=sys.stderr,
        )
        return 1
    return int(code or 0)


def run_replay_dashboard(mcap_path: Path, config: MonitorConfig, args: argparse.Namespace) -> int:
    """`uav-energy replay LOG` without --headless."""
    dash = DashboardConfig()
    if getattr(args, "export", None):
        print(
            "uav-energy: --export is done by `replay --headless`; the dashboard only shows the replay",
            file=sys.stderr,
        )
    buffer = StateBuffer(dash.history_length)
    speed = (
        args.speed if args.speed and args.speed > 0 else 1.0
    )  # 0 (as fast as possible) means 1x here
    player = ReplayPlayer(
        mcap_path, config, buffer, start_s=args.start, end_s=args.end, speed=speed, dashboard=dash
    )
    name = Path(getattr(args, "log", mcap_path)).name
    return run_app(ReplayDashboard(buffer, player, config=dash, title=f"replay {name}"))


def run_live_app(
    source: Any,
    monitor: EnergyMonitor,
    *,
    title: str,
    export_path: Path | None = None,
    export_now: bool = False,
    copy_input: bool = False,
    publisher: Any = None,
    duration_s: float | None = None,
    dashboard: DashboardConfig | None = None,
) -> int:
    """The live dashboard over an opened source (``uav-energy live`` and ``uav-energy demo``)."""
    dash = dashboard or DashboardConfig()
    buffer = StateBuffer(dash.history_length)
    feed = LiveFeed(
        source,
        monitor,
        buffer,
        description=title,
        export_path=export_path,
        export_now=export_now,
        copy_input=copy_input,
        export_metadata={"connect": title},
        publisher=publisher,
    )
    app = LiveDashboard(buffer, feed, config=dash, title=title)
    if duration_s is not None:

        def _stop_later() -> None:
            app.set_timer(duration_s, lambda: app.exit(0))

        app.call_later(_stop_later)
    code = run_app(app)
    for path in feed.exports:
        print(one_line(f"uav-energy: exported predictions to {path}"), file=sys.stderr)
    return code


def run_live_dashboard(config: MonitorConfig, args: argparse.Namespace, spec: LiveSpec) -> int:
    """`uav-energy live` without --headless, on the link ``spec`` describes."""
    from uav_energy.sinks.publish import PredictionPublisher
    from uav_energy.sources.factory import open_live

    source = open_live(spec)
    publisher = None
    try:
        if args.publish:
            publisher = PredictionPublisher(
                args.publish, system_id=args.sysid or 1, allow_remote=args.allow_remote
            )
        return run_live_app(
            source,
            EnergyMonitor(config),
            title=args.connect,
            export_path=args.export,
            export_now=args.export is not None,
            copy_input=args.copy_input,
            publisher=publisher,
            duration_s=args.duration,
        )
    finally:
        source.close()
        if publisher is not None:
            publisher.close()
