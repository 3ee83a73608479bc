"""Mission Planner .waypoints files (QGC WPL 110): read by the same item rules as a .plan,
so the two files of one mission give one mission; bad files refused in one line."""

from __future__ import annotations

import json
from importlib import resources

import pytest

from uav_energy.errors import MissionError
from uav_energy.missions import load_mission
from uav_energy.missions.builtin import load_mission_with_notes
from uav_energy.missions.waypoints_file import loads_waypoints
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.planner import plan_mission

HOME = "0\t1\t0\t16\t0\t0\t0\t0\t45.38500000\t-75.71700000\t79.000000\t1"


def survey_plan_path():
    return resources.files("uav_energy") / "data" / "missions" / "survey.plan"


def waypoints_of_the_survey_plan() -> str:
    """The survey's .plan transcribed column by column into a .waypoints file, as Mission
    Planner writes one (home in item 0 in the absolute frame, 8 decimals, tabs)."""
    data = json.loads(survey_plan_path().read_text(encoding="utf-8"))
    lat, lon, alt = data["mission"]["plannedHomePosition"]
    lines = ["QGC WPL 110", f"0\t1\t0\t16\t0\t0\t0\t0\t{lat:.8f}\t{lon:.8f}\t{alt:.6f}\t1"]
    for i, it in enumerate(data["mission"]["items"], start=1):
        p = [0.0 if v is None else float(v) for v in it["params"]]
        cols = [i, 0, it["frame"], it["command"], *(f"{x:.8f}" for x in p[:4])]
        cols += [f"{p[4]:.8f}", f"{p[5]:.8f}", f"{p[6]:.6f}", int(it["autoContinue"])]
        lines.append("\t".join(str(c) for c in cols))
    return "\n".join(lines) + "\n"


def test_a_plan_and_a_waypoints_file_of_the_survey_give_the_same_totals(tmp_path):
    path = tmp_path / "survey.waypoints"
    path.write_text(waypoints_of_the_survey_plan(), encoding="utf-8")
    with resources.as_file(survey_plan_path()) as plan_file:
        from_plan = plan_mission(load_mission(plan_file), PHANTOM2_E300)
    from_wpl = plan_mission(load_mission(path), PHANTOM2_E300)
    assert len(from_wpl.legs) == len(from_plan.legs) == 48
    for key in ("total_time_s", "total_energy_j", "total_charge_as", "margin_s"):
        assert getattr(from_wpl, key) == pytest.approx(getattr(from_plan, key), rel=1e-3), key
    assert from_wpl.feasible is from_plan.feasible
    assert from_wpl.point_of_no_return.distance_m == pytest.approx(
        from_plan.point_of_no_return.distance_m, rel=1e-3
    )


def test_ignored_items_are_listed_never_silent(tmp_path):
    text = "\n".join(
        [
            "QGC WPL 110",
            HOME,
            "1\t0\t3\t178\t1\t8\t-1\t0\t0\t0\t0\t1",  # DO_CHANGE_SPEED
            "2\t0\t3\t16\t0\t0\t0\t0\t45.386\t-75.717\t30\t0",
        ]
    )
    wp = loads_waypoints(text, source="x.waypoints")
    assert len(wp.mission.waypoints) == 1
    assert any("DO_CHANGE_SPEED" in n for n in wp.notes)
    assert any("autocontinue is 0" in n for n in wp.notes)
    path = tmp_path / "x.waypoints"
    path.write_text(text, encoding="utf-8")
    assert load_mission_with_notes(path)[1] == wp.notes


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ("QGC WPL 120\n" + HOME, "first line must be 'QGC WPL 110'"),
        ("", "first line must be"),
        ("QGC WPL 110\n" + HOME, "no waypoint, loiter or takeoff"),
        ("QGC WPL 110\n", "no mission items"),
        ("QGC WPL 110\n" + HOME + "\n1\t0\t3\t16\t0\t0\t0", "12 fields"),
        (
            "QGC WPL 110\n" + HOME + "\n2\t0\t3\t16\t0\t0\t0\t0\t45.3\t-75.7\t30\t1",
            "expected 1, got 2",
        ),
        ("QGC WPL 110\n" + HOME + "\n1\t0\t3\t16\t0\t0\t0\t0\tnan\t-75.7\t30\t1", "finite"),
        (
            "QGC WPL 110\n" + HOME + "\n1\t0\t3\t16\t0\t0\t0\t0\tabc\t-75.7\t30\t1",
            "lat must be a number",
        ),
        ("QGC WPL 110\n" + HOME + "\n1\t0\t3\t16\t-5\t0\t0\t0\t45.3\t-75.7\t30\t1", "hold time"),
        ("QGC WPL 110\n1\t1\t0\t16\t0\t0\t0\t0\t45.3\t-75.7\t30\t1", "expected 0, got 1"),
        ("QGC WPL 110\n0\t1\t0\t22\t0\t0\t0\t0\t45.3\t-75.7\t30\t1", "item 0 must be home"),
    ],
)
def test_bad_files_are_refused_in_one_line_naming_the_place(text, says):
    with pytest.raises(MissionError) as err:
        loads_waypoints(text, source="bad.waypoints")
    msg = str(err.value)
    assert says in msg and msg.startswith("bad.waypoints") and "\n" not in msg
