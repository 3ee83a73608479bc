"""The replay player without a screen: pacing, pause and seeking in its own thread."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

import pytest

from uav_energy.dashboard.replay_player import ReplayPlayer
from uav_energy.dashboard.state import StateBuffer
from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.sources.replay import ReplaySource

from .fixtures import SURVEY_LOG


@contextmanager
def running(player: ReplayPlayer) -> Iterator[ReplayPlayer]:
    thread = threading.Thread(target=player.run, daemon=True)
    thread.start()
    try:
        yield player
    finally:
        player.stop()
        thread.join(10)
        assert not thread.is_alive()


def wait_for(cond, timeout: float = 20.0) -> None:  # type: ignore[no-untyped-def]
    end = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < end, "timed out"
        time.sleep(0.01)


def straight_run(end_s: float) -> EnergyMonitor:
    mon = EnergyMonitor(MonitorConfig())
    src = ReplaySource(SURVEY_LOG, end_s=end_s)
    for item in src:
        for s in item.samples:
            mon.update(s)
    src.close()
    return mon


def test_paced_replay_runs_at_the_chosen_speed():
    player = ReplayPlayer(SURVEY_LOG, MonitorConfig(), StateBuffer(), end_s=10.0, speed=20.0)
    t = time.monotonic()
    with running(player):
        wait_for(lambda: player.finished)
        wall = time.monotonic() - t
    assert wall == pytest.approx(10.0 / 20.0, abs=0.35)
    assert player.position_s == pytest.approx(10.0, abs=0.2)


def test_pause_holds_the_position_and_resume_goes_on():
    player = ReplayPlayer(SURVEY_LOG, MonitorConfig(), StateBuffer(), end_s=30.0, speed=10.0)
    with running(player):
        wait_for(lambda: player.position_s > 1.0)
        player.toggle_pause()
        assert player.paused
        time.sleep(0.1)
        held = player.position_s
        time.sleep(0.3)
        assert player.position_s == held
        player.toggle_pause()
        wait_for(lambda: player.position_s > held + 0.5)


def test_seeking_back_replays_from_the_start_and_reaches_the_same_state_as_a_straight_run():
    buf = StateBuffer()
    player = ReplayPlayer(SURVEY_LOG, MonitorConfig(), buf, end_s=40.0, speed=100.0, paused=True)
    with running(player):
        player.seek_to(30.0)
        wait_for(lambda: player.seeking_to_s is None and player.position_s >= 29.9)
        target = player.position_s - 15.0
        player.seek_by(-15.0)
        assert player.seeking_to_s == pytest.approx(target)
        wait_for(lambda: player.seeking_to_s is None)
        assert player.restarts == 1 and player.paused
        assert player.position_s == pytest.approx(target, abs=0.1)
        mon = player.monitor
        assert mon is not None
        reference = straight_run(player.position_s + 1e-6)
        assert mon.consumed_model_as == pytest.approx(reference.consumed_model_as, rel=1e-9)
        assert buf.snapshot().prediction is mon.latest


def test_repeated_seeks_add_up_and_are_clamped_to_the_window():
    player = ReplayPlayer(
        SURVEY_LOG, MonitorConfig(), StateBuffer(), start_s=5.0, end_s=25.0, paused=True
    )
    player.seek_by(10.0)
    player.seek_by(10.0)
    assert player.seeking_to_s == pytest.approx(25.0)
    player.seek_by(100.0)
    assert player.seeking_to_s == pytest.approx(25.0)
    player.seek_to(-3.0)
    assert player.seeking_to_s == pytest.approx(5.0)
