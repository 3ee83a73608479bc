"""The current-only rung's per-phase currents (issue 18): what is learnt per phase, how a
leg's stages split into phases, and the pricer's hook that prices with them."""

import math

import numpy as np
import pytest

from uav_energy.estimator.mission_cost import RouteSpec, price_routes
from uav_energy.estimator.phase_currents import (
    MIN_PHASE_S,
    PhaseCurrents,
    StageCurrents,
    leg_phase_times_s,
    phase_key,
)
from uav_energy.model import hover, motion
from uav_energy.model.motor import coefficients
from uav_energy.model.params import PHANTOM2_E300

NS = 1_000_000_000
V = PHANTOM2_E300
FORCE = hover.external_force_n(V.airframe, np.zeros(3))


def _fly(pc: PhaseCurrents, t0_s: float, seconds: float, velocity, currents) -> float:
    """Reports every 0.1 s: velocity fixed, current from ``currents(k)``."""
    n = round(seconds / 0.1)
    for k in range(n):
        t = int((t0_s + 0.1 * k) * NS)
        pc.observe_velocity(t, velocity)
        pc.observe_current(t, currents(k))
    return t0_s + seconds


def test_phase_keys_follow_the_phase_rule_and_bin_the_cruise_by_horizontal_speed():
    assert phase_key(0.5, 0.2) == "hover"
    assert phase_key(0.5, 2.0) == "climb"
    assert phase_key(3.0, -1.0) == "descent"
    assert phase_key(3.0, 0.1) == "cruise 2-4 m/s"
    assert phase_key(1.2, 0.0) == "cruise 0-2 m/s"
    assert phase_key(11.9, 0.0) == "cruise 10-12 m/s"


def test_each_phase_learns_its_own_time_weighted_mean_and_spread():
    pc = PhaseCurrents()
    t = _fly(pc, 0.0, 20.0, (0.0, 0.0, 0.0), lambda k: 10.0 + (1.0 if k % 2 else -1.0))
    t = _fly(pc, t, 30.0, (5.0, 0.0, 0.0), lambda k: 25.0)
    _fly(pc, t, 10.0, (0.0, 0.0, 2.0), lambda k: 30.0)
    got = pc.phases()
    assert set(got) == {"hover", "cruise 4-6 m/s", "climb"}
    assert got["hover"].mean_a == pytest.approx(10.0, abs=0.06)
    assert got["hover"].sd_a == pytest.approx(1.0, rel=0.01)
    assert got["cruise 4-6 m/s"].mean_a == pytest.approx(25.0, rel=1e-9)
    assert got["cruise 4-6 m/s"].sd_a == pytest.approx(0.0, abs=1e-4)
    assert got["climb"].time_s == pytest.approx(10.0, abs=0.11)
    assert pc.learnt("descent") is None


def test_a_gap_in_the_reports_is_not_learnt_from():
    pc = PhaseCurrents()
    t = _fly(pc, 0.0, 10.0, (0.0, 0.0, 0.0), lambda k: 10.0)
    # 30 s without a report, then 10 s more: the gap is not charged to the hover
    _fly(pc, t + 30.0, 10.0, (0.0, 0.0, 0.0), lambda k: 10.0)
    assert pc.phases()["hover"].time_s == pytest.approx(19.8, abs=0.11)


def test_a_phase_seen_too_briefly_is_not_yet_learnt():
    pc = PhaseCurrents()
    _fly(pc, 0.0, MIN_PHASE_S / 2, (0.0, 0.0, 0.0), lambda k: 10.0)
    assert "hover" in pc.phases() and pc.learnt("hover") is None


@pytest.mark.parametrize(
    "end", [(100.0, 0.0, 0.0), (30.0, 40.0, 10.0), (0.0, 0.0, 25.0), (5.0, 0.0, -30.0)]
)
def test_a_legs_phase_times_add_up_to_its_stages_and_follow_its_ramp(end):
    start = (0.0, 0.0, 10.0)
    end = (end[0], end[1], end[2] + 10.0)
    d = motion.leg_stage_durations_floats(
        V.airframe, start, end, tuple(FORCE), V.airframe.max_rotor_speed_rad_s
    )
    pieces = leg_phase_times_s(start, end, d)
    for stage, (got, want) in enumerate(zip(pieces, d, strict=True)):
        assert sum(t for _, t in got) == pytest.approx(want, rel=1e-12)
        if stage in (0, 2, 4) and want > 0:
            assert [k for k, _ in got] == ["hover"]
    # the ramp: below the hover limits the share of time is speed / peak
    dist = math.dist(start, end)
    peak = 2 * dist / (d[1] + d[3])
    h = math.hypot(end[0] - start[0], end[1] - start[1]) / dist
    w = (end[2] - start[2]) / dist
    s_hover = min(1.0 / h if h else math.inf, 0.5 / abs(w) if w else math.inf)
    hover_t = dict(pieces[1]).get("hover", 0.0)
    assert hover_t == pytest.approx(min(s_hover / peak, 1.0) * d[1], rel=1e-9)


def _route():
    pts = np.array([[0, 0, 20], [60, 0, 20], [60, 40, 20], [0, 40, 5]], dtype=float)
    return RouteSpec(pts, np.array([0.0, 10.0, 0.0, 5.0]), np.zeros(4), 0.0)


def _price(stages=None):
    return price_routes(
        V,
        coefficients(V.motor),
        "paper",
        (0.0, 0.0, 0.0),
        FORCE,
        [_route()],
        stage_currents=stages,
    )[0]


def test_with_nothing_learnt_the_hook_prices_the_models_currents_times_the_scale():
    model = _price()
    hooked = StageCurrents(PhaseCurrents(), 1.3)
    cost = _price(hooked)
    assert cost.time_s == model.time_s
    assert [d for _, d in cost.segments] == [d for _, d in model.segments]
    for (i, _), (i_model, _) in zip(cost.segments, model.segments, strict=True):
        assert i == pytest.approx(1.3 * i_model, rel=1e-12)
    assert cost.charge_as == pytest.approx(1.3 * model.charge_as, rel=1e-12)
    assert cost.energy_j == pytest.approx(1.3 * model.energy_j, rel=1e-12)
    p = hooked.pricing()
    assert not p.learnt and "hover" in p.fallback and "not yet flown" in p.note()


def test_learnt_phases_price_their_share_of_each_stage():
    # a vehicle that draws 12 A hovering and 40 A at any speed: the price is those currents
    # times each phase's time in the route's stages
    pc = PhaseCurrents()
    t = _fly(pc, 0.0, 60.0, (0.0, 0.0, 0.0), lambda k: 12.0)
    for vh in np.arange(1.0, 40.0, 2.0):
        t = _fly(pc, t, 6.0, (float(vh), 0.0, 0.0), lambda k: 40.0)
    t = _fly(pc, t, 6.0, (0.0, 0.0, 3.0), lambda k: 40.0)
    t = _fly(pc, t, 6.0, (0.0, 0.0, -3.0), lambda k: 40.0)
    stages = StageCurrents(pc, 1.0)
    cost = _price(stages)
    assert not stages.pricing().fallback
    spec = _route()
    start = (0.0, 0.0, 0.0)
    want = 0.0
    for a, b, hold in zip([start, *spec.points_m[:-1]], spec.points_m, spec.holds_s, strict=True):
        a, b = tuple(map(float, a)), tuple(map(float, b))
        d = motion.leg_stage_durations_floats(
            V.airframe, a, b, tuple(FORCE), V.airframe.max_rotor_speed_rad_s
        )
        for pieces in leg_phase_times_s(a, b, d):
            want += sum(t * (12.0 if k == "hover" else 40.0) for k, t in pieces)
        want += 12.0 * hold
    assert cost.charge_as == pytest.approx(want, rel=1e-9)
    assert cost.end_hover_current_a == pytest.approx(12.0, rel=1e-9)


def test_the_monitor_prices_the_mission_with_the_phases_it_learnt_on_current_only():
    from uav_energy.estimator.config import MonitorConfig
    from uav_energy.estimator.monitor import EnergyMonitor
    from uav_energy.missions import load_mission
    from uav_energy.samples import BatterySample, PositionSample

    mission = load_mission("survey")
    mon = EnergyMonitor(MonitorConfig(pack_count=2, mission=mission))
    t0 = 1_800_000_000 * NS
    start = mission.start_m
    for k in range(300):  # 30 s hovering at the start at 12 A
        t = t0 + k * NS // 10
        mon.update(PositionSample(t, 1, start, (0.0, 0.0, 0.0)))
        mon.update(BatterySample(t, 1, 0, 16.0, 12.0, math.nan, math.nan, math.nan))
    priced = mon.forecaster.priced
    assert mon.load_source == "current only" and priced.cost is not None
    holds = [i for i, d in priced.cost.segments if i == pytest.approx(12.0, rel=1e-9)]
    assert holds  # the holds at the waypoints: the hover's learnt 12 A
    assert priced.cost.end_hover_current_a == pytest.approx(12.0, rel=1e-9)
    assert "learnt in hover" in priced.note and "not yet flown" in priced.note
    assert "cruise" in priced.note.split("not yet flown")[0]  # named among the fallbacks


def test_the_price_note_joins_adjacent_cruise_bins():
    from uav_energy.estimator.phase_currents import PhasePricing

    p = PhasePricing(
        ("hover", "cruise 0-2 m/s", "cruise 2-4 m/s", "cruise 6-8 m/s"),
        ("climb", "cruise 4-6 m/s", "cruise 8-10 m/s", "cruise 10-12 m/s"),
        1.25,
    )
    assert p.note() == (
        "priced with the currents learnt in hover, cruise 0-4 m/s, cruise 6-8 m/s; climb, "
        "cruise 4-6 m/s, cruise 8-12 m/s not yet flown: the model's current x1.25 (the "
        "averaged load over the model's hover current)"
    )


def test_an_empty_route_ends_at_the_hooks_hover_current():
    empty = RouteSpec(np.zeros((0, 3)), np.zeros(0), np.zeros(0), 0.0)
    model, hooked = (
        price_routes(
            V, coefficients(V.motor), "paper", (0.0, 0.0, 0.0), FORCE, [empty], stage_currents=s
        )[0]
        for s in (None, StageCurrents(PhaseCurrents(), 1.5))
    )
    assert hooked.end_hover_current_a == pytest.approx(1.5 * model.end_hover_current_a, rel=1e-12)
