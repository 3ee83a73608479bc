"""The live dashboard under a 10,000 msg/s burst: the screen keeps refreshing and the feed
counts every frame that was sent."""

from __future__ import annotations

import asyncio
import subprocess
import sys
import time

from tests.hardening.test_burst import SENDER
from uav_energy.dashboard.app import LiveDashboard
from uav_energy.dashboard.live_feed import LiveFeed
from uav_energy.dashboard.state import StateBuffer
from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.sources.live import LiveSource


def test_the_dashboard_stays_responsive_and_drops_nothing_under_a_burst():
    async def body() -> None:
        source = LiveSource("udpin:127.0.0.1:0", request_mission=False)
        port = source.link.conn.port.getsockname()[1]
        buf = StateBuffer()
        feed = LiveFeed(source, EnergyMonitor(MonitorConfig()), buf, description="burst")
        app = LiveDashboard(buf, feed, title="burst")
        async with app.run_test(size=(100, 30)) as pilot:
            proc = subprocess.Popen(
                [sys.executable, "-c", SENDER, str(port), "10000", "3"],
                stdout=subprocess.PIPE,
                text=True,
            )
            ticks0, t0 = app.ticks, time.monotonic()
            while proc.poll() is None:
                await pilot.pause(0.1)
            rate = (app.ticks - ticks0) / (time.monotonic() - t0)
            sent = int(proc.stdout.read().split()[0]) if proc.stdout else 0
            deadline = time.monotonic() + 10
            while feed.frames < sent and time.monotonic() < deadline:
                await pilot.pause(0.1)
            print(f"UI refresh {rate:.1f} Hz during the burst; {feed.frames} of {sent} frames")
            assert rate >= 3.0  # the UI kept refreshing (10 Hz configured)
            assert feed.frames == sent
        source.close()

    asyncio.run(body())
