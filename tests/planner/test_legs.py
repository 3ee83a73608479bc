"""Per leg: the six stages' times from the model, the hold as its own row, each pack's state
of charge along the route, and the DLC harvest where a source is configured (n/a, with why,
where none is)."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from uav_energy.missions import load_mission
from uav_energy.model import motion
from uav_energy.model.motor import coefficients
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.planner import plan_mission
from uav_energy.planner.leg_detail import NO_DLC
from uav_energy.planner.report import leg_lines, plan_dict

V = PHANTOM2_E300


@pytest.fixture(scope="module")
def survey():
    return plan_mission(load_mission("survey"), V)


def test_the_five_travel_stages_add_up_to_the_priced_travel_time(survey):
    for leg in survey.legs:
        assert len(leg.stage_times_s) == 6
        assert sum(leg.stage_times_s[:5]) == pytest.approx(leg.travel_time_s, rel=1e-9)
        assert leg.stage_times_s[5] == leg.hold_s
        assert all(t > 0 for t in leg.stage_times_s[:5])


def test_the_stage_times_are_the_models_plan_of_the_leg(survey):
    leg = survey.legs[3]
    plan = motion.plan_leg(
        V.airframe,
        coefficients(V.motor),
        np.array(leg.start_m),
        np.array(leg.end_m),
        np.array(survey.external_force_n),
    )
    assert leg.stage_times_s[:5] == pytest.approx(list(plan.stage_durations_s), rel=1e-12)
    # full acceleration and full braking (stages 2, 4) take most of a 100 m leg
    assert leg.stage_times_s[1] + leg.stage_times_s[3] > 0.7 * leg.travel_time_s


def test_travel_and_hold_rows_add_up_to_the_leg(survey):
    for leg in survey.legs:
        assert leg.travel_energy_j + leg.hold_energy_j == pytest.approx(leg.energy_j, rel=1e-12)
        assert leg.travel_charge_as + leg.hold_charge_as == pytest.approx(leg.charge_as, rel=1e-12)
        # the hold is the last segment the pricer gives the leg
        i_hold, d_hold = leg.cost.segments[-1]
        assert d_hold == leg.hold_s
        assert leg.hold_charge_as == pytest.approx(i_hold * d_hold, rel=1e-12)
    rows = leg_lines(survey)
    assert sum(1 for r in rows if " travel " in r) == len(survey.legs)
    assert sum(1 for r in rows if " hold " in r) == sum(1 for leg in survey.legs if leg.hold_s > 0)


def test_each_packs_state_of_charge_along_the_route_with_the_hand_over(survey):
    cap = [V.battery.capacity_as] * survey.packs
    for leg in survey.legs:
        socs = leg.pack_state_of_charge_end
        assert len(socs) == survey.packs
        mean = sum(s * c for s, c in zip(socs, cap, strict=True)) / sum(cap)
        assert mean == pytest.approx(leg.state_of_charge_end, rel=1e-12)
    flown = [leg.discharging_pack_end for leg in survey.legs]
    first_on_two = flown.index(1)  # the hand-over to the second pack
    assert set(flown[:first_on_two]) == {0}
    before = [leg.pack_state_of_charge_end[0] for leg in survey.legs[:first_on_two]]
    assert all(b > a for b, a in itertools.pairwise(before))  # pack 1 drains
    # pack 2 is kept full (charging from the laser) until it is flown on
    assert survey.legs[first_on_two - 1].pack_state_of_charge_end[1] == pytest.approx(1.0)


def test_the_dlc_harvest_falls_away_from_the_source(survey):
    near, far = survey.legs[0], max(survey.legs, key=lambda leg: leg.dlc.distance_m)
    assert near.dlc.distance_m < far.dlc.distance_m
    assert near.dlc.harvested_power_w > far.dlc.harvested_power_w > 0
    assert near.dlc_charge_as == pytest.approx(
        near.travel_charge_a * near.travel_time_s + near.hold_charge_a * near.hold_s
    )
    out = plan_dict(survey)
    assert out["legs"][0]["dlc_harvested_power_w"] > 0
    assert not any(k.startswith("legs[].dlc") for k in out["not_available"])


def test_without_a_dlc_source_the_dlc_fields_are_na_and_say_why():
    mission = dataclasses.replace(
        load_mission("survey"), dlc_source_m=None, dlc_source_power_w=None
    )
    out = plan_dict(plan_mission(mission, V))
    leg = out["legs"][0]
    assert leg["dlc_harvested_power_w"] is None and leg["dlc_charge_as"] is None
    assert leg["dlc_charge_current_a"] == 0.0  # no laser: nothing charges
    assert out["not_available"]["legs[].dlc_harvested_power_w"] == NO_DLC


def test_every_null_total_says_why(survey):
    paper = plan_dict(plan_mission(load_mission("paper"), V))
    assert paper["point_of_no_return"] is None and paper["empty_time_s"] is None
    assert "within reach" in paper["not_available"]["point_of_no_return"]
    assert "do not run dry" in paper["not_available"]["empty_time_s"]
    q = plan_dict(survey)["point_of_no_return"]
    assert q["waypoint_seq"] == survey.legs[q["leg"]].seq  # the mission item
    assert len(q["position_m"]) == 3  # local ENU x, y, z from home
    assert "point_of_no_return" not in plan_dict(survey)["not_available"]
