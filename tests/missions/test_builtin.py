"""Built-in missions and load_mission: the paper's geometry exactly, the survey's shape."""

import itertools
import math

import pytest

from uav_energy.errors import MissionError
from uav_energy.missions import builtin_names, dumps_mission, dumps_plan, load_mission
from uav_energy.paper.experiment import PAPER_EXPERIMENT


def test_builtin_names():
    assert builtin_names() == ("paper", "survey")


def test_paper_mission_is_section_v_exactly():
    m = load_mission("paper")
    e = PAPER_EXPERIMENT
    assert m.start_m == e.initial_m
    (wp,) = m.waypoints
    assert wp.position_m == e.destination_m
    assert wp.hold_s == e.hover_duration_s and wp.comm_power_w == e.comm_power_w
    assert m.comm_power_w == e.comm_power_w and m.travel_comm_power_w == 0.0
    assert m.external_force_n == e.external_force_n and m.wind_force_n == (0.0, 0.0, 0.0)
    assert m.dlc_source_m == e.dlc_source_m and m.dlc_source_power_w is e.dlc_source_power_w is None
    assert m.rotor_speed_rad_s is None  # v_max, as in the paper
    # Carleton University, Ottawa
    assert m.origin.lat_deg == pytest.approx(45.3876) and m.origin.lon_deg == pytest.approx(
        -75.6960
    )


def test_survey_is_a_lawnmower_of_eight_lanes():
    m = load_mission("survey")
    assert m.start_m == (0.0, 0.0, 40.0) and len(m.waypoints) == 48
    assert all(w.position_m[2] == 40.0 and w.hold_s == 5.0 for w in m.waypoints)
    assert m.comm_power_w == 5.0 and m.travel_comm_power_w == 1.0
    assert m.wind_force_n == (1.5, -1.0, 0.0) and m.external_force_n is None
    assert m.dlc_source_m == (0.0, 0.0, 0.0) and m.dlc_source_power_w == 300.0
    lanes = [m.waypoints[6 * k : 6 * k + 6] for k in range(8)]
    for k, lane in enumerate(lanes):
        assert {w.position_m[0] for w in lane} == {100.0 * (k + 1)}  # 100 m apart
        norths = [w.position_m[1] for w in lane]
        assert norths == (sorted(norths) if k % 2 == 0 else sorted(norths, reverse=True))
        assert max(norths) - min(norths) == 500.0
    steps = [math.dist(a.position_m, b.position_m) for a, b in itertools.pairwise(m.waypoints)]
    assert all(s == 100.0 for s in steps)  # a waypoint every 100 m, lane changes included


def test_load_mission_reads_files(tmp_path):
    survey = load_mission("survey")
    t = tmp_path / "s.TOML"
    t.write_text(dumps_mission(survey))
    assert load_mission(t) == survey
    p = tmp_path / "s.plan"
    p.write_text(dumps_plan(survey))
    from_plan = load_mission(str(p))
    assert [w.hold_s for w in from_plan.waypoints] == [w.hold_s for w in survey.waypoints]


@pytest.mark.parametrize("spec", ["papers", "survey.json", ""])
def test_unknown_names_list_the_builtins(spec):
    # the list is the hint, said once (the CLI prints "reason (hint: ...)")
    with pytest.raises(MissionError, match=r"not a built-in mission|unknown") as err:
        load_mission(spec)
    assert err.value.hint and "built-in missions: paper, survey" in err.value.hint
    assert "built-in missions" not in str(err.value)


def test_a_missing_file_lists_the_builtins(tmp_path):
    f = tmp_path / "gone.plan"
    with pytest.raises(MissionError, match=r"no such file$") as err:
        load_mission(f)
    assert str(err.value).startswith(str(f))
    assert err.value.hint and "built-in missions: paper, survey" in err.value.hint
