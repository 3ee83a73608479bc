"""Missions: validation, and MAVLink items out (to_items) and back in (from_items)."""

import math
from dataclasses import replace

import pytest

from uav_energy.errors import MissionError
from uav_energy.missions import GeoOrigin, Mission, MissionItem, Waypoint, import_items
from uav_energy.missions.items import (
    MAV_CMD_NAV_LAND,
    MAV_CMD_NAV_LOITER_TIME,
    MAV_CMD_NAV_LOITER_UNLIM,
    MAV_CMD_NAV_RETURN_TO_LAUNCH,
    MAV_CMD_NAV_TAKEOFF,
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL,
    MAV_FRAME_GLOBAL_INT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    MAV_FRAME_LOCAL_NED,
    MAV_FRAME_MISSION,
)

ORIGIN = GeoOrigin(45.3876, -75.6960, 70.0)
MAV_CMD_DO_CHANGE_SPEED = 178
MAV_CMD_DO_SET_SERVO = 183


def make_mission(**changes) -> Mission:
    base = Mission(
        name="t",
        origin=ORIGIN,
        start_m=(0.0, 0.0, 30.0),
        waypoints=(
            Waypoint((100.0, 0.0, 30.0), 5.0),
            Waypoint((100.0, 100.0, 40.0), 0.0, 2.0),
            Waypoint((-250.5, 333.3, 12.25), 17.5),
        ),
        comm_power_w=5.0,
    )
    return replace(base, **changes)


def dist(a, b) -> float:
    return math.dist(a, b)


def item(seq, command=MAV_CMD_NAV_WAYPOINT, *, lat=None, lon=None, z=30.0, p1=0.0, frame=6):
    lat = ORIGIN.lat_deg if lat is None else lat
    lon = ORIGIN.lon_deg if lon is None else lon
    return MissionItem(seq, command, frame, param1=p1, x=round(lat * 1e7), y=round(lon * 1e7), z=z)


def at(east, north):
    lat, lon, _ = ORIGIN.to_global(east, north, 0.0)
    return {"lat": lat, "lon": lon}


HOME = MissionItem(0, MAV_CMD_NAV_WAYPOINT, MAV_FRAME_GLOBAL_INT, x=453876000, y=-756960000, z=70.0)


# --- validation -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("changes", "key"),
    [
        ({"name": ""}, "name"),
        ({"start_m": (0.0, math.nan, 1.0)}, "start_m"),
        ({"start_m": (0.0, 1.0)}, "start_m"),
        ({"waypoints": ()}, "waypoint"),
        ({"wind_force_n": (math.inf, 0.0, 0.0)}, "wind_force_n"),
        (
            {"wind_force_n": (1.0, 0.0, 0.0), "external_force_n": (0.0, 0.0, -12.74)},
            "external_force_n",
        ),
        ({"comm_power_w": -1.0}, "comm_power_w"),
        ({"travel_comm_power_w": math.nan}, "travel_comm_power_w"),
        ({"dlc_source_power_w": 100.0}, "dlc.source_power_w"),
        ({"dlc_source_m": (0.0, 0.0, 0.0), "dlc_source_power_w": -1.0}, "dlc.source_power_w"),
        ({"rotor_speed_rad_s": 0.0}, "rotor_speed_rad_s"),
        ({"origin": (45.0, -75.0, 0.0)}, "origin"),
    ],
)
def test_invalid_missions_are_mission_errors_naming_the_key(changes, key):
    with pytest.raises(MissionError, match=f"key '{key}'"):
        make_mission(**changes)


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"position_m": (0.0, 0.0, math.nan)}, "position_m"),
        ({"position_m": (0.0, 0.0, 1.0), "hold_s": -1.0}, "hold_s"),
        ({"position_m": (0.0, 0.0, 1.0), "hold_s": math.inf}, "hold_s"),
        ({"position_m": (0.0, 0.0, 1.0), "comm_power_w": -0.1}, "comm_power_w"),
    ],
)
def test_invalid_waypoints_are_mission_errors(kwargs, key):
    with pytest.raises(MissionError, match=f"key '{key}'"):
        Waypoint(**kwargs)


def test_external_force_with_zero_wind_is_fine_and_values_are_normalised():
    m = make_mission(external_force_n=[-5, 3, -12.74], start_m=[1, 2, 3])
    assert m.external_force_n == (-5.0, 3.0, -12.74) and m.start_m == (1.0, 2.0, 3.0)
    assert all(isinstance(v, float) for v in m.start_m)


def test_seq_is_provenance_not_identity():
    assert Waypoint((1.0, 2.0, 3.0), seq=4) == Waypoint((1.0, 2.0, 3.0), seq=-1)


# --- to_items ---------------------------------------------------------------------------


def test_items_follow_the_ardupilot_convention():
    m = make_mission()
    items = m.to_items()
    home = items[0]
    assert (home.seq, home.command, home.frame) == (0, MAV_CMD_NAV_WAYPOINT, MAV_FRAME_GLOBAL_INT)
    assert (home.x, home.y, home.z) == (453876000, -756960000, 70.0)
    assert [i.seq for i in items] == [0, 1, 2, 3]
    assert [i.current for i in items] == [0, 1, 0, 0]
    for it, wp in zip(items[1:], m.waypoints, strict=True):
        assert it.command == MAV_CMD_NAV_WAYPOINT
        assert it.frame == MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
        assert it.param1 == wp.hold_s and it.z == wp.position_m[2]
        assert isinstance(it.x, int) and isinstance(it.y, int) and it.autocontinue == 1


def test_items_round_trip_within_the_degE7_quantisation_and_then_exactly():
    m = make_mission()
    back = Mission.from_items(m.to_items(), template=m)
    # 1e-7 deg rounds to within 0.5e-7 deg: 5.6 mm north, 3.9 mm east at 45 deg
    for a, b in zip(m.waypoints, back.waypoints, strict=True):
        assert (
            abs(a.position_m[1] - b.position_m[1])
            <= 0.5e-7 * ORIGIN.meridian_radius_m * math.pi / 180
        )
        assert abs(a.position_m[0] - b.position_m[0]) <= 4.0e-3
        assert a.position_m[2] == b.position_m[2] and a.hold_s == b.hold_s
    assert [w.seq for w in back.waypoints] == [1, 2, 3]
    again = Mission.from_items(back.to_items(), template=m)
    for a, b in zip(back.waypoints, again.waypoints, strict=True):
        assert dist(a.position_m, b.position_m) < 1e-6 and a.hold_s == b.hold_s
    assert back.to_items() == again.to_items()


def test_from_items_takes_everything_else_from_the_template():
    m = make_mission(external_force_n=(-5.0, 3.0, -12.74), dlc_source_m=(1.0, 2.0, 0.0))
    back = Mission.from_items(m.to_items(), template=m, start_m=(5.0, 5.0, 5.0))
    assert back.start_m == (5.0, 5.0, 5.0)
    assert replace(back, start_m=m.start_m, waypoints=m.waypoints) == m
    assert back.waypoints[1].comm_power_w is None  # items carry no comm power


# --- from_items: commands ---------------------------------------------------------------


def test_takeoff_climbs_in_place_and_a_takeoff_to_the_start_altitude_is_ignored():
    t = make_mission(start_m=(10.0, 20.0, 30.0))
    r = import_items(
        [
            HOME,
            item(1, MAV_CMD_NAV_TAKEOFF, z=30.0, lat=0, lon=0),
            item(2, MAV_CMD_NAV_TAKEOFF, z=50.0),
        ],
        template=t,
    )
    assert [w.position_m for w in r.mission.waypoints] == [(10.0, 20.0, 50.0)]
    assert r.mission.waypoints[0].seq == 2
    assert r.ignored_count == 1 and r.ignored[0].seq == 1 and r.home_skipped


def test_loiter_time_holds_and_zero_lat_lon_means_here():
    t = make_mission(start_m=(10.0, 20.0, 30.0))
    r = import_items(
        [
            HOME,
            item(1, MAV_CMD_NAV_LOITER_TIME, p1=12.0, **at(50.0, 60.0)),
            item(2, lat=0, lon=0, z=80.0, p1=3.0),
        ],
        template=t,
    )
    (w1, w2) = r.mission.waypoints
    assert w1.hold_s == 12.0 and dist(w1.position_m, (50.0, 60.0, 30.0)) < 0.01
    assert w2.position_m == (w1.position_m[0], w1.position_m[1], 80.0) and w2.hold_s == 3.0


def test_rtl_returns_above_home_then_descends_and_ends_the_mission():
    t = make_mission()
    r = import_items(
        [
            HOME,
            item(1, **at(100.0, 0.0), z=40.0),
            item(2, MAV_CMD_NAV_RETURN_TO_LAUNCH, lat=0, lon=0, z=0.0, frame=2),
            item(3, **at(5.0, 5.0)),
        ],
        template=t,
    )
    pos = [w.position_m for w in r.mission.waypoints]
    assert pos[1:] == [(0.0, 0.0, 40.0), (0.0, 0.0, 0.0)]
    assert [w.seq for w in r.mission.waypoints] == [1, 2, 2]
    assert [i.seq for i in r.ignored] == [3] and "ends the mission" in r.ignored[0].reason


def test_land_descends_where_it_is_or_at_its_position():
    t = make_mission()
    here = import_items(
        [HOME, item(1, **at(100.0, 0.0), z=40.0), item(2, MAV_CMD_NAV_LAND, lat=0, lon=0, z=0.0)],
        template=t,
    )
    assert here.mission.waypoints[-1].position_m[2] == 0.0
    assert dist(here.mission.waypoints[-1].position_m[:2], (100.0, 0.0)) < 0.01
    there = import_items(
        [
            HOME,
            item(1, **at(100.0, 0.0), z=40.0),
            item(2, MAV_CMD_NAV_LAND, **at(0.0, 200.0), z=0.0),
        ],
        template=t,
    )
    a, b = there.mission.waypoints[1:]
    assert a.position_m[2] == 40.0 and dist(a.position_m[:2], (0.0, 200.0)) < 0.01
    assert b.position_m == (a.position_m[0], a.position_m[1], 0.0)


def test_non_navigation_items_are_ignored_and_counted():
    t = make_mission()
    items = [
        HOME,
        MissionItem(1, MAV_CMD_DO_CHANGE_SPEED, MAV_FRAME_MISSION, param1=1.0, param2=8.0),
        item(2, **at(100.0, 0.0)),
        MissionItem(3, MAV_CMD_DO_SET_SERVO, MAV_FRAME_MISSION, param1=9.0, param2=1500.0),
    ]
    r = import_items(items, template=t)
    assert len(r.mission.waypoints) == 1 and r.ignored_count == 2
    assert "not a navigation" in r.ignored[1].reason and "DO_SET_SERVO" in r.ignored[1].describe()


def test_amsl_frames_subtract_the_origin_altitude():
    t = make_mission()
    for frame in (MAV_FRAME_GLOBAL, MAV_FRAME_GLOBAL_INT):
        m = Mission.from_items([HOME, item(1, z=170.0, frame=frame, **at(10.0, 0.0))], template=t)
        assert m.waypoints[0].position_m[2] == 100.0
    for frame in (MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_FRAME_GLOBAL_RELATIVE_ALT_INT):
        m = Mission.from_items([HOME, item(1, z=170.0, frame=frame, **at(10.0, 0.0))], template=t)
        assert m.waypoints[0].position_m[2] == 170.0


def test_home_detection_and_override():
    t = make_mission()
    first = item(0, **at(10.0, 0.0), z=30.0)  # a real waypoint at seq 0 (PX4 style)
    r = import_items([first, item(1, **at(20.0, 0.0))], template=t)
    assert not r.home_skipped and len(r.mission.waypoints) == 2
    r = import_items([first, item(1, **at(20.0, 0.0))], template=t, home=True)
    assert r.home_skipped and len(r.mission.waypoints) == 1
    r = import_items([HOME, item(1, **at(20.0, 0.0))], template=t, home=False)
    assert len(r.mission.waypoints) == 2 and r.mission.waypoints[0].position_m[2] == 0.0


BAD_ITEMS = [
    (item(1, z=math.nan), "z"),
    (item(1, z=math.inf), "z"),
    (MissionItem(1, 16, 6, x=910000000, y=0, z=10.0), "x"),
    (MissionItem(1, 16, 6, x=-910000000, y=0, z=10.0), "x"),
    (MissionItem(1, 16, 6, x=450000000, y=1810000000, z=10.0), "y"),
    (item(1, p1=-1.0), "param1"),
    (item(1, p1=math.nan), "param1"),
    (item(1, MAV_CMD_NAV_LOITER_TIME, p1=-5.0), "param1"),
    (item(1, frame=MAV_FRAME_LOCAL_NED), "frame"),
    (item(1, frame=10), "frame"),
    (item(1, MAV_CMD_NAV_LOITER_UNLIM), "command"),
    (item(1, 82), "command"),
    (item(1, MAV_CMD_NAV_TAKEOFF, z=math.nan), "z"),
]


@pytest.mark.parametrize(("bad", "key"), BAD_ITEMS)
def test_bad_items_are_mission_errors_naming_the_item(bad, key):
    with pytest.raises(MissionError) as err:
        Mission.from_items(
            [HOME, item(1, **at(1.0, 1.0)), replace(bad, seq=2)], template=make_mission()
        )
    assert err.value.item == 2 and err.value.key == key
    assert str(err.value).startswith("mission items: item 2, key ")


def test_items_with_nothing_to_fly_are_an_error():
    with pytest.raises(MissionError, match="no waypoint"):
        Mission.from_items([HOME], template=make_mission())
