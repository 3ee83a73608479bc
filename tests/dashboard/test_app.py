"""The dashboard driven by Textual's Pilot: panels fill from a replay, keys drive the
replay's worker, staleness shows when a live stream stops, export toggles."""

from __future__ import annotations

import asyncio
import html
import re
import time
from pathlib import Path

import pytest
from textual.widgets import Digits, ProgressBar

from uav_energy.dashboard.app import LiveDashboard, ReplayDashboard
from uav_energy.dashboard.config import DashboardConfig
from uav_energy.dashboard.live_feed import LiveFeed
from uav_energy.dashboard.replay_player import ReplayPlayer
from uav_energy.dashboard.state import StateBuffer
from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.logfile.reader import LogReader
from uav_energy.missions import load_mission

from .fixtures import SURVEY_LOG, FakeLiveSource

SIZE = (100, 30)


def screen_text(app) -> str:  # type: ignore[no-untyped-def]
    """What the terminal shows, as plain text lines (rebuilt from the SVG screenshot's text
    runs, which Rich places on a grid of 12.2 x 24.4 px cells)."""
    svg = app.export_screenshot()
    rows: dict[float, list[str]] = {}
    for x, y, run in re.findall(r'<text[^>]* x="([\d.]+)" y="([\d.]+)"[^>]*>([^<]*)</text>', svg):
        col = round(float(x) / 12.2)
        line = rows.setdefault(float(y), [" "] * 300)
        for i, ch in enumerate(html.unescape(run).replace("\xa0", " ")):
            if col + i < len(line):
                line[col + i] = ch
    return "\n".join("".join(rows[y]).rstrip() for y in sorted(rows))


async def until(pilot, cond, timeout: float = 20.0) -> None:  # type: ignore[no-untyped-def]
    end = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < end, "timed out"
        await pilot.pause(0.05)


def replay_app(
    end_s: float = 120.0, speed: float = 1.0, paused: bool = False
) -> tuple[ReplayDashboard, ReplayPlayer]:
    buf = StateBuffer()
    config = MonitorConfig(mission=load_mission("survey"))
    player = ReplayPlayer(SURVEY_LOG, config, buf, end_s=end_s, speed=speed, paused=paused)
    return ReplayDashboard(buf, player, title="replay survey_drain.mcap"), player


def test_panels_fill_from_a_replay_log():
    async def body() -> None:
        app, player = replay_app(end_s=60.0, paused=True)
        async with app.run_test(size=SIZE) as pilot:
            player.seek_to(40.0)
            await until(pilot, lambda: player.seeking_to_s is None and player.position_s > 39.0)
            await pilot.pause(0.3)
            snap = app.state.snapshot()
            assert (
                snap.prediction is not None and snap.prediction.remaining_flight_time_s is not None
            )
            text = screen_text(app)
            for heading in (
                "Remaining flight time",
                "Rotors",
                "Link",
                "Battery",
                "Mission",
                "DLC",
                "History",
                "Alerts",
                "model fit",
            ):
                assert heading in text
            assert snap.model_fit is not None and "reports" in text  # the learnt vehicle
            assert "90% band" in text
            assert "M1" in text and "rpm" in text and "ArduPilot" in text
            assert "survey wp" in text and "y1 y2" in text and "PAUSED" in text
            digits = app.query_one("#remaining", Digits)
            assert digits.value not in ("", "--:--")
            assert app.refreshes >= 2
            assert (
                "CRITICAL" in text
            )  # the survey cannot be finished with the reserve (the monitor says)

    asyncio.run(body())


def test_keys_change_speed_pause_and_position_and_the_position_bar_moves():
    async def body() -> None:
        app, player = replay_app(end_s=120.0, speed=1.0)
        async with app.run_test(size=SIZE) as pilot:
            bar = app.query_one("#position", ProgressBar)
            await until(pilot, lambda: player.position_s > 0.5)
            await pilot.press("space")
            assert player.paused
            await pilot.press("plus", "plus")
            assert player.speed == 5.0
            await pilot.press("minus")
            assert player.speed == 2.0
            before = bar.progress
            await pilot.press("right", "right")
            await until(pilot, lambda: player.seeking_to_s is None and player.position_s > 19.0)
            await pilot.pause(0.2)
            assert bar.progress > before + 18.0
            await pilot.press("left")
            await until(pilot, lambda: player.seeking_to_s is None and player.restarts == 1)
            assert 9.0 < player.position_s < 11.0
            await pilot.press("end")
            await until(pilot, lambda: player.position_s > 119.0)
            await pilot.pause(0.2)
            assert bar.progress == pytest.approx(bar.total, abs=0.5)
            await pilot.press("home")
            await until(pilot, lambda: player.seeking_to_s is None and player.restarts == 2)
            assert player.position_s < 0.5
            await pilot.press("space")
            assert not player.paused
            await until(pilot, lambda: player.position_s > 1.0)
            assert player.paused is False and player.speed == 2.0

    asyncio.run(body())


def test_stale_shows_when_the_live_stream_stops():
    async def body() -> None:
        source = FakeLiveSource(seconds=8.0)
        buf = StateBuffer()
        feed = LiveFeed(source, EnergyMonitor(MonitorConfig()), buf, description="fake link")
        app = LiveDashboard(buf, feed, title="fake link")
        async with app.run_test(size=SIZE) as pilot:
            await until(pilot, lambda: source.exhausted and buf.snapshot().prediction is not None)
            await pilot.pause(0.2)
            assert "STALE" not in screen_text(app)
            await until(pilot, lambda: "STALE" in screen_text(app), timeout=10.0)
            snap = app.state.snapshot()
            assert snap.is_stale("rotors")
            assert snap.prediction is not None and "rotors" in snap.prediction.stale

    asyncio.run(body())


def test_export_key_starts_and_finishes_an_mcap_of_the_predictions(tmp_path: Path):
    async def body() -> None:
        source = FakeLiveSource(seconds=8.0, per_poll=20, started=False)
        buf = StateBuffer()
        out = tmp_path / "live.mcap"
        feed = LiveFeed(
            source, EnergyMonitor(MonitorConfig()), buf, description="fake link", export_path=out
        )
        app = LiveDashboard(buf, feed, title="fake link")
        async with app.run_test(size=SIZE) as pilot:
            await pilot.press("e")
            await until(pilot, lambda: feed.exporting_to == out)
            source.started.set()
            await until(pilot, lambda: source.exhausted)
            await pilot.pause(0.2)
            await pilot.press("e")
            await until(pilot, lambda: feed.exporter is None)
        with LogReader(out) as reader:
            topics = {t.topic: t.message_count for t in reader.summary().topics}
        assert topics.get("/energy/prediction", 0) > 10

    asyncio.run(body())


def test_help_lists_the_keys_and_every_key_is_in_the_footer():
    async def body() -> None:
        app, _player = replay_app(end_s=5.0, paused=True)
        async with app.run_test(size=SIZE) as pilot:
            keys = ("Pause/Play", "Speed", "Seek", "Start/End", "Help", "Quit")
            # the footer is drawn after the first frame: wait for it rather than a fixed
            # pause (a loaded machine took longer than 0.2 s once); a missing key times out
            await until(pilot, lambda: all(desc in screen_text(app) for desc in keys))
            await pilot.press("question_mark")
            await until(pilot, lambda: "seek back / forward" in screen_text(app))
            await pilot.press("escape")
            await until(pilot, lambda: "seek back / forward" not in screen_text(app))

    asyncio.run(body())


def test_the_screen_refreshes_at_the_configured_rate_while_the_worker_ingests_flat_out():
    async def body() -> None:
        buf = StateBuffer()
        player = ReplayPlayer(SURVEY_LOG, MonitorConfig(), buf, speed=100.0)
        app = ReplayDashboard(buf, player, config=DashboardConfig(refresh_hz=10.0))
        async with app.run_test(size=SIZE) as pilot:
            ticks0, t0 = app.ticks, time.monotonic()
            await pilot.pause(1.5)
            rate = (app.ticks - ticks0) / (time.monotonic() - t0)
            # bounded (never above the configured 10 Hz) and alive; a loaded 2-core CI box slows it
            assert 3.0 <= rate <= 11.0
            assert player.position_s > 30.0  # the worker went on meanwhile

    asyncio.run(body())
