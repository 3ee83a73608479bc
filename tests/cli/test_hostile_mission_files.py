"""A mission or profile file built to break the reader gets one line naming what is wrong:
JSON or TOML nested thousands of levels deep (was a RecursionError traceback), and a
coordinate of 1e300 (was numpy overflow warnings, then whatever the overflow caused)."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import pytest

from tests.cli_guard import run_cli

ROOT = Path(__file__).resolve().parents[2]
MISSIONS = ROOT / "src" / "uav_energy" / "data" / "missions"
PAPER_TOML = (MISSIONS / "paper.toml").read_text(encoding="utf-8")
DEEP = 5000


def _one_line(argv: list[object], code: int = 2) -> str:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = run_cli(argv)
    assert not caught, [str(w.message) for w in caught]
    assert r.code == code, r.stderr
    assert len(r.error_lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert "Warning" not in r.stderr, r.stderr
    return r.error_lines[0]


def _plan(**changes: float) -> dict:
    """The built-in survey plan cut to three items, with item 1's params changed."""
    plan = json.loads((MISSIONS / "survey.plan").read_text(encoding="utf-8"))
    plan["mission"]["items"] = plan["mission"]["items"][:3]
    index = {"lat": 4, "lon": 5, "alt": 6, "hold": 0}
    for name, value in changes.items():
        plan["mission"]["items"][1]["params"][index[name]] = value
    return plan


@pytest.mark.parametrize(
    ("name", "text"),
    [
        ("deep.plan", '{"a":' + "[" * DEEP + "]" * DEEP + "}"),
        ("deep_object.plan", '{"a":' * DEEP + "1" + "}" * DEEP),
        ("deep.toml", 'name = "x"\nstart_m = ' + "[" * DEEP + "]" * DEEP + "\n"),
        ("deep_table.toml", "a = " + "{b = " * 3000 + "1" + "}" * 3000 + "\n"),
    ],
    ids=["plan-arrays", "plan-objects", "toml-arrays", "toml-tables"],
)
def test_a_mission_nested_thousands_deep_is_one_line(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    line = _one_line(["sim", "--mission", path, "--duration", "1"])
    assert str(path) in line and "nested too deeply" in line


def test_a_profile_nested_thousands_deep_is_one_line(tmp_path):
    path = tmp_path / "deep.toml"
    path.write_text("a = " + "[" * DEEP + "]" * DEEP + "\n", encoding="utf-8")
    line = _one_line(["paper", "--profile", path])
    assert str(path) in line and "nested too deeply" in line


@pytest.mark.parametrize(
    ("changes", "where"),
    [
        ({"alt": 1e300}, "item 1, key 'params[6]'"),
        ({"alt": -1e300}, "item 1, key 'params[6]'"),
        ({"lat": 1e300}, "item 1, key 'params[4]'"),
        ({"lon": -1e300}, "item 1, key 'params[5]'"),
    ],
)
def test_a_plan_waypoint_at_1e300_is_refused_naming_the_item_and_field(tmp_path, changes, where):
    path = tmp_path / "far.plan"
    path.write_text(json.dumps(_plan(**changes)), encoding="utf-8")
    line = _one_line(["sim", "--mission", path, "--duration", "1"])
    assert f"{path}: {where}" in line and "1e+300" in line


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        (
            "position_m = [160.0, 80.0, 100.0]",
            "position_m = [1e300, 80.0, 100.0]",
            "waypoint[0].position_m",
        ),
        (
            "position_m = [160.0, 80.0, 100.0]",
            "position_m = [160.0, 80.0, 1e300]",
            "waypoint[0].position_m",
        ),
        (
            "position_m = [160.0, 80.0, 100.0]",
            "lat_deg = 45.39\nlon_deg = -75.69\nalt_m = 1e300",
            "waypoint[0].alt_m",
        ),
        ("start_m = [100.0, 50.0, 50.0]", "start_m = [1e300, 50.0, 50.0]", "start_m"),
        ("source_m = [160.0, 80.0, 0.0]", "source_m = [1e300, 80.0, 0.0]", "dlc.source_m"),
        (
            "external_force_n = [-5.0, 3.0, -12.74]",
            "external_force_n = [-5.0, 3.0, -1e300]",
            "external_force_n",
        ),
        (
            "external_force_n = [-5.0, 3.0, -12.74]",
            "wind_force_n = [1e300, 0.0, 0.0]",
            "wind_force_n",
        ),
    ],
)
def test_a_toml_mission_value_at_1e300_is_refused_naming_the_key(tmp_path, old, new, key):
    assert old in PAPER_TOML
    path = tmp_path / "far.toml"
    path.write_text(PAPER_TOML.replace(old, new), encoding="utf-8")
    line = _one_line(["sim", "--mission", path, "--duration", "1"])
    assert f"{path}: key '{key}'" in line and "1e+300" in line


def test_a_waypoint_across_the_globe_is_still_a_mission(tmp_path):
    """The bounds are sane, not tight: the antipode of home (20,000 km) can be given."""
    from uav_energy.missions import loads_toml

    text = PAPER_TOML.replace(
        "position_m = [160.0, 80.0, 100.0]", "lat_deg = -45.0\nlon_deg = 104.0\nalt_m = 10000.0"
    )
    (wp,) = loads_toml(text, source="far.toml").waypoints
    assert abs(wp.position_m[1]) > 1e7 and wp.position_m[2] == 10000.0


def test_a_log_message_nested_thousands_deep_is_one_line(tmp_path):
    """The same decoder reads a log's JSON messages (a foreign MCAP without raw frames)."""
    from mcap.writer import Writer

    path = tmp_path / "deep.mcap"
    with open(path, "wb") as f:
        w = Writer(f)
        w.start()
        schema = w.register_schema("HEARTBEAT", "jsonschema", b"{}")
        channel = w.register_channel("/mavlink/HEARTBEAT", "json", schema)
        for t, data in ((1, b'{"mavpackettype": "HEARTBEAT"}'), (2, b"[" * DEEP + b"]" * DEEP)):
            w.add_message(channel, log_time=t * 10**9, data=data, publish_time=t * 10**9)
        w.finish()
    line = _one_line(["replay", path, "--headless"])
    assert str(path) in line and "nested too deeply" in line


SURVEY = ROOT / "replay_logs" / "survey_drain.mcap"


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ("hold_s = 20.0\n", "hold_s = 1e300\n", "waypoint[0].hold_s"),
        (
            "hold_s = 20.0\ncomm_power_w = 5.0",
            "hold_s = 20.0\ncomm_power_w = 1e300",
            "waypoint[0].comm_power_w",
        ),
        ("comm_power_w = 5.0  ", "comm_power_w = 1e300  ", "comm_power_w"),
        ("travel_comm_power_w = 0.0", "travel_comm_power_w = 1e300", "travel_comm_power_w"),
        (
            "travel_comm_power_w = 0.0",
            "travel_comm_power_w = 0.0\nrotor_speed_rad_s = 1e300",
            "rotor_speed_rad_s",
        ),
        (
            "source_m = [160.0, 80.0, 0.0]",
            "source_m = [160.0, 80.0, 0.0]\nsource_power_w = 1e300",
            "dlc.source_power_w",
        ),
    ],
    ids=["hold", "waypoint-comm", "comm", "travel-comm", "rotor-speed", "dlc-power"],
)
def test_a_mission_time_power_or_speed_of_1e300_is_refused_naming_the_key(tmp_path, old, new, key):
    """A replay with such a mission had overflowed (OverflowError traceback for a power,
    numpy warnings for a rotor speed, a margin of -1e300 s for a hold time)."""
    assert old in PAPER_TOML
    path = tmp_path / "big.toml"
    path.write_text(PAPER_TOML.replace(old, new, 1), encoding="utf-8")
    line = _one_line(["replay", SURVEY, "--headless", "--end", "5", "--mission", path])
    assert f"{path}: key '{key}'" in line and "1e+300" in line


def test_a_plan_hold_time_of_1e300_is_refused_naming_the_item(tmp_path):
    path = tmp_path / "long.plan"
    path.write_text(json.dumps(_plan(hold=1e300)), encoding="utf-8")
    line = _one_line(["replay", SURVEY, "--headless", "--end", "5", "--mission", path])
    assert f"{path}: item 1, key 'params[0]'" in line and "1e+300" in line


@pytest.mark.parametrize(
    ("flag", "value"), [("--external-force", "0,0,-1e300"), ("--dlc-source", "1e300,0,0")]
)
def test_a_force_or_source_option_of_1e300_is_refused(flag, value):
    line = _one_line(["replay", SURVEY, "--headless", "--end", "5", flag, value])
    assert flag in line and "within" in line
