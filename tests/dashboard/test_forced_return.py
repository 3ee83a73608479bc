"""The "time until forced return" bar and the point of no return on the mission panel.

The bar's figure is checked against PX4's comparison worked out from the monitor's own
numbers and configuration (remaining - (factor x return time + margin)) on a replayed state;
the point of no return against `uav-energy plan` at take-off, and on the panel from the
buffer a replay filled (the watch stepped by hand: no worker, no clock)."""

from __future__ import annotations

import asyncio
from dataclasses import replace
from types import SimpleNamespace

import pytest

from uav_energy.dashboard import no_return as nr
from uav_energy.dashboard.app import LiveDashboard, ReplayDashboard
from uav_energy.dashboard.config import DashboardConfig
from uav_energy.dashboard.levels import CRITICAL, OK, UNKNOWN, WARNING, clock, forced_return
from uav_energy.dashboard.live_feed import LiveFeed
from uav_energy.dashboard.no_return import NoReturnWatch, no_return_from
from uav_energy.dashboard.replay_player import ReplayPlayer
from uav_energy.dashboard.state import FixedState, Snapshot, StateBuffer
from uav_energy.dashboard.widgets import ForcedReturnBar, MissionPanel
from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.estimate import Estimate, PricingState
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.missions import load_mission
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.pipeline import replay_log
from uav_energy.planner import plan_mission
from uav_energy.sinks.base import Callback

from .fixtures import (
    NOW,
    OK_PREDICTION,
    SURVEY_LOG,
    FakeLiveSource,
    ok_snapshot,
    replay_snapshot,
    snapshot,
)
from .test_app import screen_text, until

SIZE = (100, 30)
CONFIG = MonitorConfig(mission=load_mission("survey"))


@pytest.fixture(scope="module")
def flight() -> list[Estimate]:
    """Every estimate of the survey replay (the whole drain flight, 603 s of log)."""
    out: list[Estimate] = []
    replay_log(SURVEY_LOG, CONFIG, sinks=[Callback(out.append)])
    return out


def pricing_states(flight: list[Estimate]) -> list[PricingState]:
    return [e.pricing for e in flight if e.pricing is not None]


def at(flight: list[Estimate], elapsed_s: float) -> Estimate:
    return next(e for e in flight if e.prediction.elapsed_s >= elapsed_s)


def bar_text(app: LiveDashboard | ReplayDashboard) -> str:
    bar = app.query_one(ForcedReturnBar)
    return bar.line(bar.snapshot, bar.content_size.width).plain


def run(app: LiveDashboard | ReplayDashboard, check) -> None:  # type: ignore[no-untyped-def]
    async def body() -> None:
        async with app.run_test(size=SIZE) as pilot:
            await pilot.pause()
            check(app)

    asyncio.run(body())


# --- the bar --------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", [LiveDashboard, ReplayDashboard])
def test_the_bar_shows_remaining_time_minus_the_safe_return_time_of_a_replayed_state(flight, kind):  # type: ignore[no-untyped-def]
    p = at(flight, 200.0).prediction
    assert p.remaining_flight_time_s is not None and p.return_time_s is not None
    safe_return = CONFIG.safety_factor * p.return_time_s + CONFIG.safety_margin_s
    expected = p.remaining_flight_time_s - safe_return  # PX4: time_remaining - safe_time_estimate
    assert p.return_margin_s == pytest.approx(expected, rel=1e-12)
    base = replay_snapshot() if kind is ReplayDashboard else ok_snapshot()
    app = kind(FixedState(replace(base, prediction=p)), title="t")

    def check(app) -> None:  # type: ignore[no-untyped-def]
        text = bar_text(app)
        assert text.startswith(f"forced return in {clock(expected)} ")
        assert f"of {clock(p.remaining_flight_time_s)} left" in text
        assert f"return {clock(p.return_time_s)}" in text
        assert f"with factor and margin {clock(safe_return)}" in text
        assert "█" in text  # the filled part: time until the forced return

    run(app, check)


@pytest.mark.parametrize(
    ("changes", "why"),
    [
        ({"return_time_s": None, "return_margin_s": None}, "no return estimate"),
        (
            {"load_source": "none", "remaining_flight_time_s": None, "return_margin_s": None},
            "no load",
        ),
        (
            {"remaining_flight_time_s": None, "return_margin_s": None},
            "none: charging faster than flying",
        ),
    ],
)
def test_the_bar_says_n_a_and_why_without_a_return_estimate_or_a_remaining_time(changes, why):  # type: ignore[no-untyped-def]
    app = LiveDashboard(FixedState(snapshot(replace(OK_PREDICTION, **changes))), title="t")

    def check(app) -> None:  # type: ignore[no-untyped-def]
        text = bar_text(app)
        assert text.startswith("forced return in n/a: ") and why in text
        assert "█" not in text

    run(app, check)


def test_the_bar_waits_for_data_before_the_first_prediction():
    text = ForcedReturnBar().line(Snapshot(), 80).plain
    assert text == "forced return in n/a: waiting for data"


def test_the_bar_is_coloured_by_the_return_level():
    cfg = DashboardConfig()
    margin = cfg.warning_margin_s
    p = OK_PREDICTION
    assert forced_return(replace(p, return_margin_s=margin + 1.0), cfg).level == OK
    assert forced_return(replace(p, return_margin_s=margin - 1.0), cfg).level == WARNING
    latched = replace(p, return_margin_s=-3.0, return_now=True)
    assert forced_return(latched, cfg).level == CRITICAL
    assert forced_return(None, cfg).level == UNKNOWN
    line = ForcedReturnBar(cfg).line(snapshot(latched), 100)
    assert line.plain.startswith(f"RETURN NOW forced return in {clock(-3.0)} ")
    assert "█" not in line.plain  # nothing left before the forced return
    assert any("red" in str(span.style) for span in line.spans)


# --- the point of no return -----------------------------------------------------------------
def test_at_take_off_the_point_of_no_return_is_the_planners(flight):  # type: ignore[no-untyped-def]
    first = pricing_states(flight)[0]
    info = no_return_from(first)
    plan = plan_mission(load_mission("survey"), PHANTOM2_E300)
    pnr = plan.point_of_no_return
    assert pnr is not None and info.status == nr.AHEAD
    assert info.waypoint_index == pnr.leg
    # priced from where the vehicle is 0.1 s in, on the packs the monitor has then
    assert info.distance_ahead_m == pytest.approx(pnr.distance_m, rel=0.005)
    assert info.time_ahead_s == pytest.approx(pnr.time_s, rel=0.005)


def test_the_point_of_no_return_comes_closer_and_is_then_passed(flight):  # type: ignore[no-untyped-def]
    states = pricing_states(flight)
    infos = [no_return_from(s) for s in states[::60]]
    ahead = [i for i in infos if i.status == nr.AHEAD]
    passed = [i for i in infos if i.status == nr.PASSED]
    assert len(ahead) >= 5 and passed, [i.status for i in infos]
    distances = [i.distance_ahead_m or 0.0 for i in ahead]
    assert distances == sorted(distances, reverse=True)  # flown towards it
    assert max(i.time_ns for i in ahead) < min(i.time_ns for i in passed)  # passed for good


def test_the_watch_computes_only_when_the_route_was_priced_again_and_drops_a_reset(flight):  # type: ignore[no-untyped-def]
    buf = StateBuffer()
    watch = NoReturnWatch(buf)
    assert not watch.step()  # nothing priced yet
    first = next(e for e in flight if e.pricing is not None)
    buf.write(first)
    assert watch.step() and buf.snapshot().no_return is not None
    assert not watch.step()  # the same price: nothing to do
    buf.write(first)
    taken = buf.take_pricing()
    assert taken is not None
    buf.reset()  # a replay starting over: a result from before is dropped
    buf.set_no_return(taken[0], no_return_from(taken[1]))
    assert buf.snapshot().no_return is None


def test_after_a_slow_computation_the_watch_waits_four_times_as_long():
    now = [0.0]

    def slow(state: PricingState) -> nr.NoReturn:
        now[0] += 0.6  # a computation of 0.6 s on the watch's (fake) clock
        return nr.NoReturn(state.time_ns, nr.NONE)

    class Source:
        def take_pricing(self):  # type: ignore[no-untyped-def]
            return (0, SimpleNamespace(time_ns=0))

        def set_no_return(self, generation: int, info: nr.NoReturn) -> None:
            pass

    watch = NoReturnWatch(Source(), clock=lambda: now[0], compute=slow)  # type: ignore[arg-type]
    assert watch.pause_s(False) == watch.period_s == 1.0
    assert watch.step()
    assert watch.last_compute_s == pytest.approx(0.6)
    assert watch.pause_s(True) == pytest.approx(0.6 / nr.MAX_DUTY)  # 2.4 s: a fifth busy


def test_the_mission_panel_marks_the_point_of_no_return_ahead(flight):  # type: ignore[no-untyped-def]
    buf = StateBuffer()
    for e in flight:
        buf.write(e)
        if e.prediction.elapsed_s >= 300.0:
            break
    app = LiveDashboard(buf, title="t")  # no feed: no workers; the watch is stepped here
    assert app.no_return is not None and app.no_return.step()
    info = buf.snapshot().no_return
    assert info is not None and info.status == nr.AHEAD and info.waypoint_index is not None
    wp = info.waypoint_index + 1

    def check(app) -> None:  # type: ignore[no-untyped-def]
        app.refresh_state()
        panel = app.query_one(MissionPanel)
        text = panel.draw(panel.snapshot, 60, 60).plain  # tall enough for every waypoint
        assert f"⚑ no return wp {wp} · " in text
        assert f"{clock(info.time_ahead_s)}" in text
        assert any(line.startswith(f"⚑{wp:>3} (") for line in text.splitlines())

    run(app, check)


def test_the_mission_panel_says_when_the_point_of_no_return_is_passed(flight):  # type: ignore[no-untyped-def]
    late = at(flight, 580.0)
    state = next(e.pricing for e in reversed(flight[: flight.index(late) + 1]) if e.pricing)
    assert state is not None
    info = no_return_from(state)
    assert info.status == nr.PASSED
    snap = snapshot(late.prediction, no_return=info, now_ns=info.time_ns)
    panel = MissionPanel()
    text = panel.draw(snap, 60, 12).plain
    assert "⚑ no return PASSED home out of reach with the reserve" in text
    assert "⚑" not in "".join(text.splitlines()[2:])  # no row is marked: it is behind


def test_the_mission_panel_says_n_a_and_why_and_an_old_point_says_its_age():
    panel = MissionPanel()
    text = panel.draw(snapshot(no_return=None), 60, 12).plain
    assert "no return n/a: not priced yet (needs a position and home)" in text
    na = nr.NoReturn(NOW, nr.NOT_AVAILABLE, "current only: the route is priced from rotor speeds")
    assert "n/a: current only" in panel.draw(snapshot(no_return=na), 60, 12).plain
    old = nr.NoReturn(NOW - 12 * 1_000_000_000, nr.NONE)
    text = panel.draw(snapshot(no_return=old), 80, 12).plain
    assert "none: home in reach from all the rest [12 s old]" in text


# --- with the workers: the replay and the live dashboards --------------------------------------
def test_the_replay_dashboards_worker_computes_the_point_of_no_return_off_the_ingest():
    async def body() -> None:
        buf = StateBuffer()
        player = ReplayPlayer(SURVEY_LOG, CONFIG, buf, end_s=30.0, speed=100.0)
        app = ReplayDashboard(buf, player, title="replay survey_drain.mcap")
        async with app.run_test(size=SIZE) as pilot:
            await until(pilot, lambda: buf.snapshot().no_return is not None)
            await pilot.pause(0.2)
            text = screen_text(app)
            assert "⚑ no return wp" in text and "forced return in" in text
            assert app.no_return is not None and app.no_return.computed >= 1

    asyncio.run(body())


def test_the_live_dashboard_shows_the_bar_and_the_point_of_no_return():
    async def body() -> None:
        source = FakeLiveSource(seconds=8.0)
        buf = StateBuffer()
        feed = LiveFeed(source, EnergyMonitor(CONFIG), buf, description="fake link")
        app = LiveDashboard(buf, feed, title="fake link")
        async with app.run_test(size=SIZE) as pilot:
            await until(pilot, lambda: buf.snapshot().no_return is not None)
            await pilot.pause(0.2)
            snap = buf.snapshot()
            assert snap.prediction is not None and snap.prediction.return_margin_s is not None
            text = screen_text(app)
            assert f"forced return in {clock(snap.prediction.return_margin_s)}" in text
            assert "⚑ no return wp" in text

    asyncio.run(body())


def test_the_monitor_hands_a_pricing_state_only_when_it_priced_the_route_again(flight):  # type: ignore[no-untyped-def]
    priced = [e for e in flight if e.pricing is not None]
    assert all(e.pricing is not None and e.pricing.time_ns == e.time_ns for e in priced)
    targets = {e.context.target_index for e in flight}
    span_s = (flight[-1].time_ns - flight[0].time_ns) / 1e9
    # once a mission period of source time, plus once per change of target (and the first)
    assert len(priced) <= span_s / CONFIG.mission_period_s + 2 * len(targets) + 1
    assert len(priced) < len(flight) / 5
