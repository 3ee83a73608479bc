"""`plan --wind-sweep`: the margin over wind speed and direction, the same pricing as
`plan --wind`, a head wind on the longest leg lowering it, the polar PNG through the output
guard and the JSON table of speeds x directions."""

from __future__ import annotations

import itertools
import json

import pytest

from tests.cli_guard import run_cli
from uav_energy.errors import InputError
from uav_energy.missions import Mission, Waypoint, load_mission
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.planner import Wind, plan_mission
from uav_energy.planner.wind import bearing_deg
from uav_energy.planner.wind_sweep import sweep_axes, sweep_wind

V = PHANTOM2_E300
PNG = b"\x89PNG\r\n\x1a\n"


def _one_long_leg() -> Mission:
    """300 m north-east, then two 100 m legs: one clearly longest leg."""
    return Mission(
        "long-leg",
        load_mission("survey").origin,
        (0.0, 0.0, 40.0),
        (
            Waypoint((212.0, 212.0, 40.0), hold_s=5.0),
            Waypoint((312.0, 212.0, 40.0), hold_s=5.0),
            Waypoint((312.0, 112.0, 40.0), hold_s=5.0),
        ),
    )


@pytest.mark.parametrize(
    "mission", [_one_long_leg(), load_mission("survey")], ids=["long", "survey"]
)
def test_the_margin_falls_as_a_head_wind_on_the_longest_leg_grows(mission):
    calm = plan_mission(mission, V, packs=1, wind=Wind(0.0, 0.0))
    longest = max(calm.legs, key=lambda leg: leg.distance_m)
    head = bearing_deg(longest.end_m[0] - longest.start_m[0], longest.end_m[1] - longest.start_m[1])
    sweep = sweep_wind(mission, V, (0.0, 2.0, 4.0, 6.0, 8.0), (head,), packs=1)
    margins = [p.margin_s for p in sweep.points]
    assert all(m is not None for m in margins)
    assert all(a > b for a, b in itertools.pairwise(margins)), margins


def test_a_sweep_point_is_what_plan_gives_in_that_wind():
    mission = load_mission("survey")
    sweep = sweep_wind(mission, V, (6.0,), (90.0, 200.0), packs=3)
    for p in sweep.points:
        plan = plan_mission(mission, V, packs=3, wind=Wind(p.speed_m_s, p.from_deg))
        assert p.margin_s == pytest.approx(plan.margin_s, rel=1e-12)
        assert p.total_charge_as == pytest.approx(plan.total_charge_as, rel=1e-12)
        assert p.feasible is plan.feasible


def test_a_wind_beyond_the_thrust_is_a_point_that_cannot_be_flown_not_an_error():
    # 14 m/s of drag (~12 N) and the weight (12.75 N) exceed the 16.8 N of full thrust
    sweep = sweep_wind(_one_long_leg(), V, (0.0, 14.0), (0.0,), packs=1)
    calm, gale = sweep.points
    assert calm.flyable and calm.margin_s is not None
    assert not gale.flyable and not gale.feasible and gale.margin_s is None
    assert sweep.boundary_m_s() == [0.0]


def test_the_axes_include_the_maximum_and_stop_below_a_full_turn():
    speeds, dirs = sweep_axes(12.0, 2.0, 30.0)
    assert speeds == (0.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0)
    assert dirs == tuple(float(d) for d in range(0, 360, 30))
    assert sweep_axes(5.0, 2.0, 90.0)[0] == (0.0, 2.0, 4.0, 5.0)
    with pytest.raises(InputError, match="more than"):
        sweep_axes(100.0, 0.001, 1.0)


def test_the_survey_sweep_writes_the_polar_png_and_a_table_of_speeds_by_directions(tmp_path):
    png = tmp_path / "sweep.png"
    r = run_cli(
        [
            "plan",
            "survey",
            "--packs",
            "3",
            "--json",
            "--sweep-plot",
            png,
            "--sweep-max-speed",
            "12",
            "--sweep-speed-step",
            "6",
            "--sweep-direction-step",
            "90",
        ]
    )
    assert r.code == 0, r.stderr
    assert png.read_bytes()[:8] == PNG
    assert not list(tmp_path.glob("*.partial-*"))
    table = json.loads(r.stdout)["wind_sweep"]
    assert table["speeds_m_s"] == [0.0, 6.0, 12.0]
    assert table["directions_from_deg"] == [0.0, 90.0, 180.0, 270.0]
    assert len(table["points"]) == 3 * 4
    assert {(p["speed_m_s"], p["from_deg"]) for p in table["points"]} == {
        (s, d) for s in (0.0, 6.0, 12.0) for d in (0.0, 90.0, 180.0, 270.0)
    }
    # 3 packs fly the survey in calm air and not in 12 m/s along its lanes (from the north)
    assert table["feasible_up_to_m_s"][0] == 6.0
    assert table["opposite_direction_max_difference_s"] < 1.0


def test_the_readable_sweep_is_a_row_per_direction(tmp_path):
    r = run_cli(
        [
            "plan",
            "survey",
            "--wind-sweep",
            "--sweep-speed-step",
            "6",
            "--sweep-direction-step",
            "120",
        ]
    )
    assert r.code == 0, r.stderr
    table = r.stdout.split("wind sweep:")[1].splitlines()
    rows = [ln for ln in table if ln.strip().startswith(("0 ", "120 ", "240 "))]
    assert len(rows) == 3
    assert all(ln.endswith("none") for ln in rows)  # 2 packs: short even in calm air
    assert "differ by at most" not in r.stdout  # 120 deg steps: no direction has its opposite


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["survey", "--wind-sweep", "--wind", "3@90"], "cannot be given with --wind"),
        (["paper", "--wind-sweep"], "verbatim"),
        (["survey", "--wind-sweep", "--sweep-speed-step", "0"], "--sweep-speed-step"),
        (["survey", "--wind-sweep", "--sweep-direction-step", "nan"], "--sweep-direction-step"),
        (["survey", "--sweep-plot", "sweep.txt"], "figure"),
    ],
)
def test_bad_sweep_input_is_one_line_and_exit_2(args, says):
    r = run_cli(["plan", *args])
    assert r.code == 2, r.stderr
    assert len(r.error_lines) == 1 and says in r.error_lines[0], r.stderr


def test_a_sweep_plot_over_the_mission_is_refused_before_any_work(tmp_path):
    wpl = tmp_path / "m.waypoints"
    wpl.write_text(
        "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t45.0\t-75.0\t70\t1\n"
        "1\t0\t3\t16\t0\t0\t0\t0\t45.001\t-75.0\t30\t1\n",
        encoding="utf-8",
    )
    r = run_cli(["plan", wpl, "--sweep-plot", wpl])
    assert r.code == 2 and "is the input" in r.error_lines[0], r.stderr
