"""The TOML mission format: round trips, and errors that name the file and the key."""

import math

import pytest

from uav_energy.errors import MissionError
from uav_energy.missions import (
    GeoOrigin,
    Mission,
    Waypoint,
    builtin_mission,
    dumps_mission,
    load_toml,
    loads_toml,
)

GOOD = """
name = "t"
start_m = [0.0, 0.0, 30.0]
comm_power_w = 5.0

[origin]
lat_deg = 45.0
lon_deg = -75.0
alt_amsl_m = 70.0

[[waypoint]]
position_m = [100.0, 0.0, 30.0]
hold_s = 5.0

[[waypoint]]
lat_deg = 45.001
lon_deg = -75.0
alt_m = 40.0
"""


def write(tmp_path, text, name="m.toml"):
    f = tmp_path / name
    f.write_text(text, encoding="utf-8")
    return f


def test_a_minimal_file_loads_with_defaults(tmp_path):
    m = load_toml(write(tmp_path, GOOD))
    assert m.name == "t" and m.origin == GeoOrigin(45.0, -75.0, 70.0)
    assert m.wind_force_n == (0.0, 0.0, 0.0) and m.external_force_n is None
    assert m.travel_comm_power_w == 0.0 and m.dlc_source_m is None and m.rotor_speed_rad_s is None
    w0, w1 = m.waypoints
    assert w0 == Waypoint((100.0, 0.0, 30.0), 5.0) and w0.seq == 1
    # the lat/lon waypoint is 0.001 deg north: M * 0.001 deg
    assert w1.position_m[0] == 0.0 and w1.position_m[2] == 40.0
    assert w1.position_m[1] == pytest.approx(
        m.origin.meridian_radius_m * math.radians(0.001), rel=1e-3
    )
    assert w1.hold_s == 0.0 and w1.comm_power_w is None and w1.seq == 2


@pytest.mark.parametrize("name", ["paper", "survey"])
def test_builtins_round_trip_exactly(name):
    m = builtin_mission(name)
    assert loads_toml(dumps_mission(m)) == m


def test_every_field_round_trips(tmp_path):
    m = Mission(
        name='odd "name" \\ ü \x7f',
        origin=GeoOrigin(-33.8688, 151.2093, 3.5),
        start_m=(1e-7, -0.0, 123.456789012345),
        waypoints=(
            Waypoint((1.0, 2.0, 3.0), 0.1, 7.25),
            Waypoint((-1e4, 2.5e3, 1.0 / 3.0), 0.0),
        ),
        wind_force_n=(0.5, -1e-3, 2.0),
        comm_power_w=0.3,
        travel_comm_power_w=1.0,
        dlc_source_m=(0.0, 0.0, 0.0),
        dlc_source_power_w=300.0,
        rotor_speed_rad_s=1000.5,
    )
    back = load_toml(write(tmp_path, dumps_mission(m)))
    assert back == m and back.name == m.name
    forced = Mission("f", m.origin, m.start_m, m.waypoints, external_force_n=(-5.0, 3.0, -12.74))
    assert loads_toml(dumps_mission(forced)) == forced


def _replace(old, new):
    assert old in GOOD
    return GOOD.replace(old, new, 1)


BROKEN = [
    # (what, text, key or line in the message)
    ("unknown top key", "colour = 1\n" + GOOD, "key 'colour'"),
    ("unknown waypoint key", _replace("hold_s = 5.0", "hold = 5.0"), "key 'waypoint[0].hold'"),
    ("unknown origin key", _replace("alt_amsl_m = 70.0", "alt_m = 70.0"), "key 'origin.alt_m'"),
    ("missing name", _replace('name = "t"', ""), "key 'name'"),
    ("missing start", _replace("start_m = [0.0, 0.0, 30.0]", ""), "key 'start_m'"),
    ("missing origin key", _replace("lon_deg = -75.0\nalt", "alt"), "key 'origin.lon_deg'"),
    ("missing waypoints", GOOD[: GOOD.index("[[waypoint]]")], "key 'waypoint'"),
    (
        "waypoint as a table",
        GOOD[: GOOD.index("[[waypoint]]")] + "[waypoint]\nposition_m = [1, 2, 3]\n",
        "key 'waypoint'",
    ),
    (
        "waypoint without position",
        _replace("position_m = [100.0, 0.0, 30.0]", ""),
        "key 'waypoint[0].position_m'",
    ),
    (
        "both positions",
        _replace("hold_s = 5.0", "hold_s = 5.0\nlat_deg = 45.0"),
        "key 'waypoint[0].lat_deg'",
    ),
    ("half a lat/lon", _replace("lon_deg = -75.0\nalt_m", "alt_m"), "key 'waypoint[1].lon_deg'"),
    ("name not a string", _replace('name = "t"', "name = 3"), "key 'name'"),
    (
        "start wrong type",
        _replace("start_m = [0.0, 0.0, 30.0]", 'start_m = "here"'),
        "key 'start_m'",
    ),
    (
        "start wrong length",
        _replace("start_m = [0.0, 0.0, 30.0]", "start_m = [0.0, 30.0]"),
        "key 'start_m'",
    ),
    ("boolean number", _replace("comm_power_w = 5.0", "comm_power_w = true"), "key 'comm_power_w'"),
    (
        "NaN position",
        _replace("position_m = [100.0, 0.0, 30.0]", "position_m = [nan, 0.0, 30.0]"),
        "key 'waypoint[0].position_m'",
    ),
    ("inf hold", _replace("hold_s = 5.0", "hold_s = inf"), "key 'waypoint[0].hold_s'"),
    ("negative hold", _replace("hold_s = 5.0", "hold_s = -5.0"), "key 'waypoint[0].hold_s'"),
    ("negative comm", _replace("comm_power_w = 5.0", "comm_power_w = -5.0"), "key 'comm_power_w'"),
    (
        "negative waypoint comm",
        _replace("hold_s = 5.0", "hold_s = 5.0\ncomm_power_w = -1"),
        "key 'waypoint[0].comm_power_w'",
    ),
    (
        "latitude out of range",
        _replace("lat_deg = 45.001", "lat_deg = 95.0"),
        "key 'waypoint[1].lat_deg'",
    ),
    (
        "origin out of range",
        _replace("lat_deg = 45.0\n", "lat_deg = 91.0\n"),
        "key 'origin.lat_deg'",
    ),
    (
        "origin not a table",
        _replace("[origin]\nlat_deg = 45.0\nlon_deg = -75.0\nalt_amsl_m = 70.0\n", "").replace(
            "comm_power_w = 5.0", "comm_power_w = 5.0\norigin = 3"
        ),
        "key 'origin'",
    ),
    (
        "wind and force",
        _replace(
            "comm_power_w = 5.0",
            "comm_power_w = 5.0\nwind_force_n = [1, 0, 0]\nexternal_force_n = [0, 0, -12.74]",
        ),
        "key 'external_force_n'",
    ),
    (
        "dlc without source",
        _replace("[[waypoint]]", "[dlc]\nsource_power_w = 300.0\n\n[[waypoint]]"),
        "key 'dlc.source_m'",
    ),
    (
        "dlc unknown key",
        _replace("[[waypoint]]", "[dlc]\nsource_m = [0, 0, 0]\npower_w = 1\n\n[[waypoint]]"),
        "key 'dlc.power_w'",
    ),
    (
        "zero rotor speed",
        _replace("comm_power_w = 5.0", "comm_power_w = 5.0\nrotor_speed_rad_s = 0"),
        "key 'rotor_speed_rad_s'",
    ),
    ("not TOML", GOOD + "\nstart_m = = 3\n", "line 20"),
]


@pytest.mark.parametrize(("what", "text", "where"), BROKEN, ids=[b[0] for b in BROKEN])
def test_broken_files_name_the_file_and_the_key(tmp_path, what, text, where):
    f = write(tmp_path, text, "broken.toml")
    with pytest.raises(MissionError) as err:
        load_toml(f)
    message = str(err.value)
    assert message.startswith(str(f)), message
    assert where in message, message
    assert "\n" not in message


def test_missing_file_is_a_mission_error(tmp_path):
    with pytest.raises(MissionError, match="cannot read file"):
        load_toml(tmp_path / "nope.toml")
