"""How each mission item the planner, the monitor and the simulator share is read (one reader,
:mod:`uav_energy.missions.commands`): loiter turns, speed changes, jumps, a take-off from the
ground, terrain frames."""

from __future__ import annotations

import math

import pytest

from uav_energy.errors import MissionError
from uav_energy.estimator.route import RouteTracker
from uav_energy.missions import GeoOrigin, Mission, MissionItem, Waypoint, import_items
from uav_energy.missions.commands import (
    LOITER_SPEED_M_S,
    MAX_EXPANDED_ITEMS,
    loiter_turns_time_s,
)
from uav_energy.missions.items import (
    MAV_CMD_NAV_LAND,
    MAV_CMD_NAV_TAKEOFF,
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL_INT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    MAV_FRAME_MISSION,
)
from uav_energy.missions.waypoints_file import loads_waypoints

ORIGIN = GeoOrigin(45.3876, -75.6960, 70.0)
LOITER_TURNS = 18
DO_JUMP = 177
DO_CHANGE_SPEED = 178
HOME = MissionItem(0, MAV_CMD_NAV_WAYPOINT, MAV_FRAME_GLOBAL_INT, x=453876000, y=-756960000, z=70.0)
TEMPLATE = Mission("t", ORIGIN, (0.0, 0.0, 30.0), (Waypoint((0.0, 0.0, 30.0)),))


def at(seq: int, east: float, north: float, up: float = 30.0, command: int = 16, **kw):
    lat, lon, _ = ORIGIN.to_global(east, north, 0.0)
    frame = kw.pop("frame", MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
    return MissionItem(seq, command, frame, x=round(lat * 1e7), y=round(lon * 1e7), z=up, **kw)


def jump(seq: int, target: float, repeats: float) -> MissionItem:
    return MissionItem(seq, DO_JUMP, MAV_FRAME_MISSION, param1=target, param2=repeats)


def read(items):
    return import_items([HOME, *items], template=TEMPLATE)


def positions(result) -> list[tuple[float, float, float]]:
    return [tuple(round(c, 1) for c in w.position_m) for w in result.mission.waypoints]  # degE7: mm


# --- NAV_LOITER_TURNS ---------------------------------------------------------------------


def test_loiter_turns_hold_the_turns_around_the_circle_at_the_loiter_speed():
    r = read([at(1, 100.0, 0.0, command=LOITER_TURNS, param1=3.0, param3=50.0)])
    (w,) = r.mission.waypoints
    assert math.dist(w.position_m, (100.0, 0.0, 30.0)) < 0.01  # flown to the centre
    assert w.hold_s == pytest.approx(3.0 * 2.0 * math.pi * 50.0 / LOITER_SPEED_M_S, rel=1e-12)
    assert any("LOITER_TURNS" in n and "hover" in n for n in r.notes)


def test_small_circles_turn_at_the_circle_rate_and_the_direction_does_not_matter():
    # ArduCopter turns at most CIRCLE_RATE (20 deg/s): 18 s a turn below 14.3 m of radius
    assert loiter_turns_time_s(2.0, 5.0) == pytest.approx(2.0 * 18.0, rel=1e-12)
    assert loiter_turns_time_s(2.0, 0.0) == pytest.approx(2.0 * 18.0, rel=1e-12)
    assert loiter_turns_time_s(2.0, -50.0) == loiter_turns_time_s(2.0, 50.0)


@pytest.mark.parametrize(
    ("param1", "param3", "key"),
    [(-1.0, 10.0, "param1"), (math.nan, 10.0, "param1"), (2.0, math.inf, "param3")],
)
def test_loiter_turns_with_bad_turns_or_radius_are_refused_naming_the_item(param1, param3, key):
    bad = at(1, 100.0, 0.0, command=LOITER_TURNS, param1=param1, param3=param3)
    with pytest.raises(MissionError) as err:
        read([bad])
    assert err.value.item == 1 and err.value.key == key and "LOITER_TURNS" in str(err.value)


# --- DO_CHANGE_SPEED ----------------------------------------------------------------------


def test_a_speed_change_is_listed_as_ignored_with_the_models_reason():
    r = read([MissionItem(1, DO_CHANGE_SPEED, MAV_FRAME_MISSION, 1.0, 8.0), at(2, 100.0, 0.0)])
    (ig,) = r.ignored
    assert ig.seq == 1 and "DO_CHANGE_SPEED" in ig.describe()
    assert "no commanded speed" in ig.reason


# --- DO_JUMP ------------------------------------------------------------------------------


def test_a_jump_repeats_the_items_from_its_target_its_repeat_count_more_times():
    r = read([at(1, 100.0, 0.0), at(2, 100.0, 100.0), jump(3, 1, 2), at(4, 0.0, 100.0)])
    assert positions(r) == [(100.0, 0.0, 30.0), (100.0, 100.0, 30.0)] * 3 + [(0.0, 100.0, 30.0)]
    assert [w.seq for w in r.mission.waypoints] == [1, 2, 1, 2, 1, 2, 4]
    assert r.ignored == ()
    assert any("DO_JUMP" in n and "2 times" in n for n in r.notes)


def test_a_jump_with_no_repeat_is_passed_by_and_a_forward_jump_skips():
    once = read([at(1, 100.0, 0.0), jump(2, 1, 0), at(3, 0.0, 100.0)])
    assert positions(once) == [(100.0, 0.0, 30.0), (0.0, 100.0, 30.0)]
    skip = read([jump(1, 3, 1), at(2, 100.0, 0.0), at(3, 0.0, 100.0)])
    assert positions(skip) == [(0.0, 100.0, 30.0)]


def test_nested_jumps_keep_their_counters_as_ardupilot_does():
    """An inner jump's count is not reset when an outer one loops back over it: the inner
    loop runs its repeats on the first pass only (AP_Mission's jump_times_run)."""
    r = read([at(1, 10.0, 0.0), at(2, 20.0, 0.0), jump(3, 2, 1), jump(4, 1, 1)])
    east = [p[0] for p in positions(r)]
    assert east == [10.0, 20.0, 20.0, 10.0, 20.0]


@pytest.mark.parametrize(
    ("bad", "says", "key"),
    [
        (jump(2, 1, -1), "repeats forever", "param2"),
        (jump(2, 1, 1.5), "whole number", "param2"),
        (jump(2, 1, math.nan), "whole number", "param2"),
        (jump(2, 7, 1), "no item 7", "param1"),
        (jump(2, 0, 1), "no item 0", "param1"),
    ],
)
def test_a_jump_that_cannot_be_followed_is_refused_in_one_line(bad, says, key):
    with pytest.raises(MissionError) as err:
        read([at(1, 100.0, 0.0), bad])
    msg = str(err.value)
    assert "\n" not in msg and says in msg and "DO_JUMP" in msg
    assert err.value.item == 2 and err.value.key == key


def test_jumps_expanding_past_the_cap_are_refused():
    with pytest.raises(MissionError) as err:
        read([at(1, 100.0, 0.0), at(2, 0.0, 0.0), jump(3, 1, MAX_EXPANDED_ITEMS)])
    assert f"more than {MAX_EXPANDED_ITEMS}" in str(err.value) and err.value.item == 3


def test_the_monitor_tracks_a_repeated_waypoint_at_its_current_pass():
    """After a jump back, MISSION_CURRENT names a seq flown before: the monitor takes its next
    pass, not its first, so the rest of the mission is not priced from the first lap."""
    items = [HOME, at(1, 100.0, 0.0), at(2, 100.0, 100.0), jump(3, 1, 2), at(4, 0.0, 100.0)]
    tracker = RouteTracker(None)
    tracker.set_items(items)
    assert tracker.mission is not None and len(tracker.mission.waypoints) == 7
    for seq, index in [(1, 0), (2, 1), (1, 2), (2, 3), (1, 4), (2, 5), (4, 6)]:
        tracker.progress(seq, None, 0)
        assert tracker.target_index == index, (seq, index)


# --- NAV_TAKEOFF --------------------------------------------------------------------------

WPL_HOME = "0\t1\t0\t16\t0\t0\t0\t0\t45.3876\t-75.696\t70\t1"


def test_a_mission_file_that_starts_with_a_takeoff_starts_on_the_ground_at_home():
    text = "\n".join(
        [
            "QGC WPL 110",
            WPL_HOME,
            "1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t30\t1",
            "2\t0\t3\t16\t0\t0\t0\t0\t45.3885\t-75.696\t30\t1",
        ]
    )
    m = loads_waypoints(text, source="t.waypoints").mission
    assert m.start_m == (0.0, 0.0, 0.0)
    assert m.waypoints[0].position_m == (0.0, 0.0, 30.0) and m.waypoints[0].seq == 1
    assert m.waypoints[1].position_m[2] == 30.0


def test_a_file_without_a_takeoff_still_starts_hovering_at_the_first_altitude():
    text = "\n".join(["QGC WPL 110", WPL_HOME, "1\t0\t3\t16\t0\t0\t0\t0\t45.3885\t-75.696\t30\t1"])
    m = loads_waypoints(text, source="t.waypoints").mission
    assert m.start_m == (0.0, 0.0, 30.0) and len(m.waypoints) == 1


# --- frames -------------------------------------------------------------------------------


@pytest.mark.parametrize("frame", [10, 11])
@pytest.mark.parametrize("command", [MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_TAKEOFF, MAV_CMD_NAV_LAND])
def test_terrain_frames_are_refused_in_one_line_naming_the_item(frame, command):
    with pytest.raises(MissionError) as err:
        read([at(1, 100.0, 0.0), at(2, 50.0, 0.0, command=command, frame=frame)])
    msg = str(err.value)
    assert "\n" not in msg and "terrain" in msg and err.value.item == 2
    assert err.value.key == "frame"


def test_a_plans_jump_names_its_target_by_do_jump_id_as_qgc_uploads_it():
    import json

    from uav_energy.missions.plan import loads_plan

    def simple(command, frame, params, jump_id):
        return {
            "type": "SimpleItem",
            "autoContinue": True,
            "command": command,
            "frame": frame,
            "params": params,
            "doJumpId": jump_id,
        }

    a = ORIGIN.to_global(100.0, 0.0, 30.0)
    b = ORIGIN.to_global(100.0, 100.0, 30.0)
    plan = {
        "fileType": "Plan",
        "version": 1,
        "mission": {
            "version": 2,
            "firmwareType": 3,
            "plannedHomePosition": [ORIGIN.lat_deg, ORIGIN.lon_deg, ORIGIN.alt_amsl_m],
            "items": [
                simple(16, 3, [0, 0, 0, None, a[0], a[1], 30], 11),
                simple(16, 3, [0, 0, 0, None, b[0], b[1], 30], 12),
                simple(DO_JUMP, 2, [11, 1, 0, 0, 0, 0, 0], 13),
            ],
        },
    }
    loaded = loads_plan(json.dumps(plan), source="ids.plan")
    assert [w.seq for w in loaded.mission.waypoints] == [1, 2, 1, 2]
    assert loaded.items[3].command == DO_JUMP and loaded.items[3].param1 == 1.0  # for upload
