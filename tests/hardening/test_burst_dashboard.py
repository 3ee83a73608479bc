"""The live dashboard under a 10,000 msg/s burst: the screen keeps refreshing and every frame
sent is accounted for: counted by the feed, or counted by the operating system as dropped
from the socket's full buffer (which the link reports: never silent).

Whether the kernel drops any depends on how long this machine's scheduler keeps the
receiver thread from the socket (the burst fills its 8 MB buffer in ~0.7 s): in a quiet
process none, on a loaded 2-core machine up to ~9% were seen (the same on the code before
the drop count existed). The bound below catches a receiver that stops draining, not the
machine's noise; the headless burst (test_burst.py) still requires every frame."""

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
            while feed.frames + (source.link.count_os_drops() or 0) < sent:
                if time.monotonic() > deadline:
                    break
                await pilot.pause(0.1)
            os_dropped = source.link.count_os_drops()
            print(
                f"UI refresh {rate:.1f} Hz during the burst; {feed.frames} of {sent} frames, "
                f"{os_dropped} dropped by the OS"
            )
            assert rate >= 3.0  # the UI kept refreshing (10 Hz configured)
            if os_dropped is None:  # not Linux: the count is not known
                assert feed.frames == sent
            else:
                assert feed.frames + os_dropped == sent  # every frame accounted for
                assert os_dropped <= 0.15 * sent
        source.close()

    asyncio.run(body())
