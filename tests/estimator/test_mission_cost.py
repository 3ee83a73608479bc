"""Pricing the rest of a route: the same time, energy, charge and load profile as flying
each leg's plan_leg stages and each hold, summed by hand."""

import numpy as np
import pytest

from uav_energy.errors import InfeasibleError
from uav_energy.estimator.mission_cost import RouteSpec, price_route, price_routes
from uav_energy.model import hover, motion
from uav_energy.model.load import hover_battery_current_a, stage_battery_currents_a
from uav_energy.model.motor import coefficients, rotor_power_w
from uav_energy.model.params import PHANTOM2_E300

V = PHANTOM2_E300
C = coefficients(V.motor)


def by_hand(start, points, holds, comm, travel_comm, fe, mode, v, first_hold=None):
    """Each leg planned on its own with plan_leg, then stages and holds summed."""
    holds = list(holds)
    if first_hold is not None:
        holds[0] = first_hold
    v_h = float(hover.hover_rotor_speed_rad_s(V.airframe, fe))
    stage_i = stage_battery_currents_a(V, v, mode, travel_comm)
    time_s = energy = charge = 0.0
    profile = []
    for a, b, hold, c in zip([start, *points[:-1]], points, holds, comm, strict=True):
        plan = motion.plan_leg(V.airframe, C, a, b, fe, rotor_speed_rad_s=v)
        durations = np.asarray(plan.stage_durations_s)
        time_s += float(durations.sum()) + hold
        energy += float(plan.travel_energy_j) + travel_comm * float(durations.sum())
        energy += hold * (4 * float(rotor_power_w(V.motor, v_h)) + c)
        i_hold = hover_battery_current_a(V, v_h, mode, c)
        charge += float(durations @ stage_i) + hold * i_hold
        profile += [(float(i), float(d)) for i, d in zip(stage_i, durations, strict=True) if d > 0]
        profile += [(i_hold, hold)] if hold > 0 else []
    return time_s, energy, charge, profile, i_hold


@pytest.mark.parametrize("n_points", [1, 2, 5])
@pytest.mark.parametrize("mode", ["paper", "power_balance"])
def test_route_price_is_the_sum_of_its_legs_and_holds(n_points, mode):
    rng = np.random.default_rng(n_points)
    start = (3.0, -4.0, 20.0)
    points = rng.uniform(-60, 60, size=(n_points, 3)) + np.array([0.0, 0.0, 30.0])
    holds = rng.uniform(0, 10, size=n_points) * (rng.random(n_points) > 0.3)
    comm = rng.uniform(0, 4, size=n_points)
    fe = hover.external_force_n(V.airframe, hover.wind_force_from_speed_n(V.airframe, [2, -1, 0]))
    v = 0.95 * V.airframe.max_rotor_speed_rad_s
    for first_hold in (None, 1.5):
        cost = price_route(V, C, mode, start, points, holds, comm, 1.2, fe, v, first_hold)
        t, e, q, profile, i_end = by_hand(
            start, [tuple(p) for p in points], holds, comm, 1.2, fe, mode, v, first_hold
        )
        assert cost.time_s == pytest.approx(t, rel=1e-12)
        assert cost.energy_j == pytest.approx(e, rel=1e-12)
        assert cost.charge_as == pytest.approx(q, rel=1e-12)
        assert cost.end_hover_current_a == pytest.approx(i_end, rel=1e-12)
        assert len(cost.segments) == len(profile)
        np.testing.assert_allclose(cost.segments, profile, rtol=1e-12)


def test_two_routes_priced_together_equal_each_priced_alone():
    fe = hover.external_force_n(V.airframe, np.zeros(3))
    home = RouteSpec(np.zeros((1, 3)), np.zeros(1), np.zeros(1), 0.5)
    mission = RouteSpec(
        np.array([[40.0, 0, 30], [40, 40, 30]]), np.array([5.0, 0]), np.ones(2), 0.5
    )
    start = (10.0, 5.0, 30.0)
    both = price_routes(V, C, "paper", start, fe, [mission, home])
    alone = [price_routes(V, C, "paper", start, fe, [r])[0] for r in (mission, home)]
    assert both == alone


def test_a_route_flown_slower_than_hover_is_infeasible():
    fe = hover.external_force_n(V.airframe, np.zeros(3))
    v_h = float(hover.hover_rotor_speed_rad_s(V.airframe, fe))
    with pytest.raises(InfeasibleError, match="hover speed"):
        price_route(
            V, C, "paper", (0, 0, 0), np.array([[10.0, 0, 0]]), [0], [0], 0, fe, 0.999 * v_h
        )


@pytest.mark.parametrize(
    ("start", "end", "fe", "v"),
    [
        # a net force along the leg that rounds to 0 (found by review): an error, not a crash
        (
            (0, 0, 10),
            (0, 0, 5),
            (0.01904462299953913, 0.6313664932711518, -13.697488964403849),
            946.0049153537564,
        ),
        ((0, 0, 0), (10, 0, 0), (0, 0, -13.0), 1e200),  # v^2 beyond a float: no thrust figure
        ((0, 0, 0), (10, 0, 0), (0, 0, -13.0), float("nan")),
    ],
)
@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")
def test_legs_at_the_edge_of_the_floats_are_infeasible_not_a_crash(start, end, fe, v):
    # (the stage currents of a 1e200 rad/s rotor overflow in numpy before the leg is refused)
    with pytest.raises(InfeasibleError, match="leg infeasible"):
        price_route(V, C, "paper", start, np.array([end], float), [0], [0], 0, np.array(fe), v)


def test_the_monitors_external_force_follows_the_wind_and_the_mission():
    """external_force_n is kept between calls (the mission re-price asks once a second)
    and made again when a wind sample or another mission arrives; it is read-only."""
    from dataclasses import replace

    from uav_energy.estimator.config import MonitorConfig
    from uav_energy.estimator.monitor import EnergyMonitor
    from uav_energy.missions import load_mission
    from uav_energy.samples import WindSample

    af = PHANTOM2_E300.airframe
    mission = load_mission("survey")
    mon = EnergyMonitor(MonitorConfig(mission=mission))
    still = mon.external_force_n()
    assert still is mon.external_force_n()
    np.testing.assert_allclose(still, hover.external_force_n(af, mission.wind_force_n))
    with pytest.raises(ValueError):
        still[0] = 1.0
    mon.update(WindSample(1_800_000_000 * 10**9, 1, (6.0, 0.0, 0.0)))
    windy = mon.external_force_n()
    want = hover.external_force_n(af, hover.wind_force_from_speed_n(af, (6.0, 0.0, 0.0)))
    np.testing.assert_allclose(windy, want)
    assert windy[0] > 0
    other = replace(mission, external_force_n=(1.0, 2.0, 3.0), wind_force_n=(0.0, 0.0, 0.0))
    mon.route.mission = other
    np.testing.assert_allclose(mon.external_force_n(), (1.0, 2.0, 3.0))


def test_each_monitor_keeps_its_own_fixed_cost_cache():
    """No module-global cache: the mission's fixed costs live in the monitor's forecaster."""
    from pathlib import Path

    from uav_energy.estimator.config import MonitorConfig
    from uav_energy.estimator.monitor import EnergyMonitor
    from uav_energy.missions import load_mission
    from uav_energy.pipeline import replay_log

    log = Path(__file__).resolve().parents[2] / "replay_logs" / "survey_drain.mcap"
    config = MonitorConfig(mission=load_mission("survey"))
    a, b = EnergyMonitor(config), EnergyMonitor(config)
    replay_log(log, config, end_s=5.0, monitor=a)
    assert len(a.forecaster.fixed_costs) >= 1
    assert len(b.forecaster.fixed_costs) == 0
    import uav_energy.estimator.mission_cost as mc

    assert not [k for k, v in vars(mc).items() if isinstance(v, dict) and not k.startswith("__")]
