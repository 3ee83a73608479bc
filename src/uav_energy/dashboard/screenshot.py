"""A screenshot of the replay dashboard at a chosen point of a log (docs/dashboard.svg).

    python -m uav_energy.dashboard.screenshot [LOG] [--at S] [--out FILE.svg] [--size WxH]

Runs the app headless (Textual's ``run_test``), lets the replay worker seek to ``--at``
seconds, pauses there, waits for the point of no return computed there, and writes
Textual's SVG export of the screen.
"""

from __future__ import annotations

import argparse
import asyncio
import time
from pathlib import Path

from uav_energy.dashboard.app import ReplayDashboard
from uav_energy.dashboard.replay_player import ReplayPlayer
from uav_energy.dashboard.state import StateBuffer
from uav_energy.estimator.config import MonitorConfig
from uav_energy.logfile.reader import LogReader
from uav_energy.missions import builtin_names, load_mission

DEFAULT_LOG = Path(__file__).resolve().parents[3] / "replay_logs" / "survey_drain.mcap"


async def screenshot(
    log: Path, at_s: float, size: tuple[int, int], timeout_s: float = 120.0
) -> str:
    with LogReader(log) as reader:
        name = reader.summary().metadata.get("mission")
    mission = load_mission(name) if name in builtin_names() else None
    buffer = StateBuffer()
    player = ReplayPlayer(log, MonitorConfig(mission=mission), buffer, paused=True)
    app = ReplayDashboard(buffer, player, title=f"replay {log.name}")
    async with app.run_test(size=size) as pilot:
        player.seek_to(at_s)
        deadline = time.monotonic() + timeout_s
        while player.seeking_to_s is not None or player.position_s < min(at_s, player.end_s) - 0.5:
            if time.monotonic() > deadline:
                raise TimeoutError(f"the replay did not reach {at_s} s in {timeout_s} s")
            await pilot.pause(0.1)
        while not _no_return_caught_up(buffer):  # its worker runs at most once a second
            if time.monotonic() > deadline:
                raise TimeoutError(f"no point of no return at {at_s} s in {timeout_s} s")
            await pilot.pause(0.1)
        await pilot.pause(0.5)
        return app.export_screenshot()


def _no_return_caught_up(buffer: StateBuffer, within_s: float = 1.5) -> bool:
    """The point of no return shown is from the last second or so of the replay."""
    snap = buffer.snapshot()
    info = snap.no_return
    if info is None or snap.now_ns is None:
        return False
    return (snap.now_ns - info.time_ns) / 1e9 <= within_s


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log", type=Path, nargs="?", default=DEFAULT_LOG)
    ap.add_argument("--at", type=float, default=200.0, metavar="S")
    ap.add_argument("--out", type=Path, default=Path("docs/dashboard.svg"))
    ap.add_argument("--size", default="100x30", metavar="WxH")
    args = ap.parse_args(argv)
    w, _, h = args.size.partition("x")
    svg = asyncio.run(screenshot(args.log, args.at, (int(w), int(h))))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(svg, encoding="utf-8")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
