"""`uav-energy plan`: the table, the JSON keys the issue names, the figure through the
output guard, and bad input refused in one line with exit code 2."""

from __future__ import annotations

import json

import pytest

from tests.cli_guard import run_cli

KEYS = {
    "total_time_s",
    "total_energy_j",
    "total_charge_as",
    "feasible",
    "margin_s",
    "batteries_required",
    "point_of_no_return",
    "legs",
}


def _one_line(r, code: int = 2) -> str:
    assert r.code == code, r.stderr
    assert len(r.error_lines) == 1 and "Traceback" not in r.stderr, r.stderr
    return r.error_lines[0]


def test_json_has_the_totals_the_legs_and_the_point_of_no_return():
    r = run_cli(["plan", "survey", "--json"])
    assert r.code == 0, r.stderr
    out = json.loads(r.stdout)
    assert set(out) >= KEYS
    assert out["feasible"] is False and out["batteries_required"] == 3
    assert len(out["legs"]) == 48
    q = out["point_of_no_return"]
    assert {"leg", "distance_m", "time_s", "position_m", "lat_deg", "lon_deg"} <= set(q)


def test_the_table_gives_the_verdict_and_a_line_per_leg():
    r = run_cli(["plan", "paper"])
    assert r.code == 0, r.stderr
    assert "feasible            yes" in r.stdout
    assert "point of no return  none" in r.stdout
    assert sum(1 for ln in r.stdout.splitlines() if ln.startswith("   0 ")) == 1


def test_ignored_items_are_listed_in_the_json(tmp_path):
    wpl = tmp_path / "m.waypoints"
    wpl.write_text(
        "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t45.0\t-75.0\t70\t1\n"
        "1\t0\t3\t178\t1\t8\t-1\t0\t0\t0\t0\t1\n"
        "2\t0\t3\t16\t0\t0\t0\t0\t45.001\t-75.0\t30\t1\n",
        encoding="utf-8",
    )
    r = run_cli(["plan", wpl, "--json"])
    assert r.code == 0, r.stderr
    assert any("DO_CHANGE_SPEED" in n for n in json.loads(r.stdout)["notes"])


def test_more_packs_and_a_wind():
    r = run_cli(["plan", "survey", "--packs", "3", "--wind", "6@0", "--reserve", "0.2", "--json"])
    assert r.code == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["packs"] == 3 and out["wind"]["speed_m_s"] == 6.0


def test_plot_is_written_as_a_png(tmp_path):
    png = tmp_path / "plan.png"
    r = run_cli(["plan", "survey", "--plot", png])
    assert r.code == 0, r.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob("*.partial-*"))


def test_plot_over_the_mission_file_is_refused_before_any_work(tmp_path):
    mission = tmp_path / "m.toml"
    mission.write_text(
        'name = "m"\nstart_m = [0.0, 0.0, 10.0]\n[origin]\nlat_deg = 45.0\nlon_deg = -75.0\n'
        "alt_amsl_m = 0.0\n[[waypoint]]\nposition_m = [10.0, 0.0, 10.0]\n",
        encoding="utf-8",
    )
    assert "is the input" in _one_line(run_cli(["plan", mission, "--plot", mission]))
    assert "figure" in _one_line(run_cli(["plan", mission, "--plot", tmp_path / "x.txt"]))
    assert not (tmp_path / "x.txt").exists()


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["nowhere"], "not a built-in mission"),
        (["missing.plan"], "no such file"),
        (["survey", "--wind", "6"], "SPEED_M_S@FROM_DEG"),
        (["survey", "--wind", "nan@0"], "wind speed"),
        (["survey", "--wind", "3@west"], "two numbers"),
        (["survey", "--reserve", "nan"], "--reserve"),
        (["survey", "--packs", "0"], "--packs"),
        (["paper", "--wind", "3@90"], "verbatim"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args, says):
    line = _one_line(run_cli(["plan", *args]))
    assert says in line and line.startswith("uav-energy: error:")


def test_a_mission_with_no_waypoints_is_refused(tmp_path):
    empty = tmp_path / "empty.waypoints"
    empty.write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t45.0\t-75.0\t70\t1\n", encoding="utf-8")
    assert "no waypoint" in _one_line(run_cli(["plan", empty]))
    toml = tmp_path / "empty.toml"
    toml.write_text(
        'name = "e"\nstart_m = [0.0, 0.0, 10.0]\n[origin]\nlat_deg = 45.0\nlon_deg = -75.0\n'
        "alt_amsl_m = 0.0\n",
        encoding="utf-8",
    )
    assert "waypoint" in _one_line(run_cli(["plan", toml]))
