"""A steady wind through the drag model: the direction it blows from, and what a head wind
on the longest leg does to the margin."""

from __future__ import annotations

import math

import pytest

from uav_energy.errors import InputError
from uav_energy.missions import Mission, Waypoint, load_mission
from uav_energy.model import hover
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.planner import Wind, parse_wind, plan_mission
from uav_energy.planner.wind import bearing_deg

V = PHANTOM2_E300


def test_a_wind_from_the_west_blows_east_with_the_drag_models_force():
    w = parse_wind("6@270")
    assert w.velocity_m_s == pytest.approx((6.0, 0.0, 0.0), abs=1e-12)
    expected = hover.wind_force_from_speed_n(V.airframe, (6.0, 0.0, 0.0))
    assert w.force_n(V.airframe) == pytest.approx(tuple(expected))
    assert parse_wind("3@0").velocity_m_s == pytest.approx((0.0, -3.0, 0.0), abs=1e-12)


@pytest.mark.parametrize(
    "text", ["6", "6@", "@90", "fast@90", "6@north", "nan@0", "6@inf", "-1@0", "1e9@0"]
)
def test_bad_wind_is_refused_in_one_line(text):
    with pytest.raises(InputError) as err:
        parse_wind(text)
    assert "\n" not in str(err.value)


def _mission_with_a_longest_leg() -> Mission:
    """300 m north, then two 100 m legs: the longest leg bears 0 deg (north)."""
    return Mission(
        "long-leg",
        load_mission("survey").origin,
        (0.0, 0.0, 40.0),
        (
            Waypoint((0.0, 300.0, 40.0), hold_s=5.0),
            Waypoint((100.0, 300.0, 40.0), hold_s=5.0),
            Waypoint((100.0, 200.0, 40.0), hold_s=5.0),
        ),
    )


@pytest.mark.parametrize(
    "mission", [_mission_with_a_longest_leg(), load_mission("survey")], ids=["long-leg", "survey"]
)
def test_a_head_wind_on_the_longest_leg_lowers_the_margin(mission):
    calm = plan_mission(mission, V, packs=1, wind=Wind(0.0, 0.0))
    longest = max(calm.legs, key=lambda leg: leg.distance_m)
    e, n = longest.end_m[0] - longest.start_m[0], longest.end_m[1] - longest.start_m[1]
    head = bearing_deg(e, n)  # a head wind blows from where the leg is going
    margins = [
        plan_mission(mission, V, packs=1, wind=Wind(s, head)).margin_s for s in (0.0, 3.0, 6.0)
    ]
    assert margins[0] > margins[1] > margins[2]
    assert all(math.isfinite(m) for m in margins)


def test_wind_replaces_the_missions_wind_and_is_refused_with_a_verbatim_force():
    survey = load_mission("survey")
    calm = plan_mission(survey, V, wind=Wind(0.0, 0.0))
    assert calm.external_force_n[:2] == (0.0, 0.0)
    with pytest.raises(InputError, match="verbatim"):
        plan_mission(load_mission("paper"), V, wind=Wind(3.0, 90.0))


def test_a_tail_wind_costs_what_the_same_head_wind_costs():
    """The six-stage model takes a constant force, not an airspeed: a wind along a leg swaps
    the accelerating and braking forces (A2 <-> A4), and so the two stages' times, whose sum
    and energy stay (docs/planning.md states it)."""
    mission = _mission_with_a_longest_leg()
    head = plan_mission(mission, V, packs=1, wind=Wind(6.0, 0.0))
    tail = plan_mission(mission, V, packs=1, wind=Wind(6.0, 180.0))
    assert head.legs[0].time_s == pytest.approx(tail.legs[0].time_s, rel=1e-9)
    assert head.legs[0].charge_as == pytest.approx(tail.legs[0].charge_as, rel=1e-9)
