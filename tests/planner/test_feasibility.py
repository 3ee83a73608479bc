"""Verdicts of the planner: feasible with the reserve, the packs required, and the point
of no return (the last point from which home is within reach with the reserve)."""

from __future__ import annotations

import pytest

from uav_energy.missions import Mission, Waypoint, load_mission
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.planner import plan_mission
from uav_energy.planner.no_return import evaluate
from uav_energy.planner.pricing import price_legs, reserve_as

V = PHANTOM2_E300


@pytest.fixture(scope="module")
def survey_on_two():
    return plan_mission(load_mission("survey"), V, packs=2)


def test_the_survey_is_too_long_for_two_packs_and_has_a_point_of_no_return(survey_on_two):
    plan = survey_on_two
    assert not plan.feasible and plan.margin_s < 0
    q = plan.point_of_no_return
    assert q is not None and q.can_return
    # before the mission fails: the time the last pack reaches the reserve
    assert q.time_s < plan.total_time_s + plan.margin_s
    assert 0 < q.distance_m < sum(leg.distance_m for leg in plan.legs)
    # on the route: on the segment of its leg
    leg = plan.legs[q.leg]
    along = sum(
        (p - a) * (b - a) for p, a, b in zip(q.position_m, leg.start_m, leg.end_m, strict=True)
    )
    assert 0 <= along <= leg.distance_m**2


def test_just_past_the_point_of_no_return_home_is_out_of_reach(survey_on_two):
    q = survey_on_two.point_of_no_return
    legs = price_legs(load_mission("survey"), V, packs=2, reserve=reserve_as(V, None))
    assert evaluate(legs, q.leg, q.progress).can_return
    assert not evaluate(legs, q.leg, q.progress + 0.001).can_return


def test_batteries_required_is_the_fewest_packs_that_fly_it(survey_on_two):
    need = survey_on_two.batteries_required
    assert need == 3
    assert not plan_mission(load_mission("survey"), V, packs=need - 1).feasible
    on_need = plan_mission(load_mission("survey"), V, packs=need)
    assert on_need.feasible and on_need.margin_s > 0
    assert on_need.batteries_required == need


def test_a_short_mission_is_within_reach_everywhere():
    plan = plan_mission(load_mission("paper"), V)
    assert plan.feasible and plan.point_of_no_return is None
    assert plan.batteries_required == 1
    assert all(q.can_return for q in plan.route_points)


def test_more_reserve_brings_the_point_of_no_return_earlier():
    survey = load_mission("survey")
    a = plan_mission(survey, V, reserve_fraction=0.1).point_of_no_return
    b = plan_mission(survey, V, reserve_fraction=0.3).point_of_no_return
    assert b.distance_m < a.distance_m


def test_a_one_way_mission_that_is_feasible_can_still_have_a_point_of_no_return():
    """1.5 km out on one pack and a long hover there: the pack flies it (it ends there), but
    not the way back after most of the hover. The point lies in the hold."""
    far = Mission(
        "one-way",
        load_mission("survey").origin,
        (0.0, 0.0, 40.0),
        (Waypoint((0.0, 1500.0, 40.0), hold_s=235.0),),
    )
    plan = plan_mission(far, V, packs=1)
    assert plan.feasible
    q = plan.point_of_no_return
    assert q is not None and q.leg == 0 and 1.0 < q.progress < 2.0  # during the hold
    assert q.position_m == pytest.approx((0.0, 1500.0, 40.0))
    assert plan.legs[0].travel_time_s < q.time_s < plan.total_time_s


def test_the_legs_add_up_to_the_route_totals(survey_on_two):
    plan = survey_on_two
    assert sum(leg.time_s for leg in plan.legs) == pytest.approx(plan.total_time_s, rel=1e-12)
    assert sum(leg.energy_j for leg in plan.legs) == pytest.approx(plan.total_energy_j, rel=1e-12)
    assert sum(leg.charge_as for leg in plan.legs) == pytest.approx(plan.total_charge_as, rel=1e-12)
    assert plan.legs[-1].end_time_s == pytest.approx(plan.total_time_s, rel=1e-12)
