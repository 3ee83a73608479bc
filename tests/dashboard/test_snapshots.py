"""SVG snapshots of the main screen at 100x30 in fixed states (no clock, no worker): the
layout and the colour coding of ok / warning / stale, live and replay.

Regenerate after a deliberate change with `pytest tests/dashboard --snapshot-update` and
look at the SVGs under __snapshots__/ before committing them."""

from __future__ import annotations

from uav_energy.dashboard.app import LiveDashboard, ReplayDashboard
from uav_energy.dashboard.state import FixedState

from .fixtures import ok_snapshot, replay_snapshot, stale_snapshot, warning_snapshot

SIZE = (100, 30)


def test_live_screen_ok(snap_compare):
    app = LiveDashboard(FixedState(ok_snapshot()), title="udpin:127.0.0.1:14550")
    assert snap_compare(app, terminal_size=SIZE)


def test_live_screen_warning(snap_compare):
    app = LiveDashboard(FixedState(warning_snapshot()), title="udpin:127.0.0.1:14550")
    assert snap_compare(app, terminal_size=SIZE)


def test_live_screen_stale(snap_compare):
    app = LiveDashboard(FixedState(stale_snapshot()), title="udpin:127.0.0.1:14550")
    assert snap_compare(app, terminal_size=SIZE)


def test_replay_screen_paused(snap_compare):
    app = ReplayDashboard(FixedState(replay_snapshot()), title="replay survey_drain.mcap")
    assert snap_compare(app, terminal_size=SIZE)
