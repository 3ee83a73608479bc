"""QGC .plan files: what QGC writes reads as the right mission, and what we write QGC opens."""

import copy
import json
import math
from importlib import resources

import pytest

from uav_energy.errors import MissionError
from uav_energy.missions import (
    GeoOrigin,
    Mission,
    Waypoint,
    builtin_mission,
    dumps_plan,
    load_plan,
    loads_plan,
)
from uav_energy.missions.items import MAV_CMD_NAV_TAKEOFF, MAV_CMD_NAV_WAYPOINT

HOME = [47.3977419, 8.545594, 487.989]


def simple(command, frame, params, auto=True, jump=1):
    return {
        "autoContinue": auto,
        "command": command,
        "doJumpId": jump,
        "frame": frame,
        "params": params,
        "type": "SimpleItem",
    }


def qgc_plan():
    """A plan shaped like the ones QGC saves (docs' example: takeoff, speed, waypoints, RTL)."""
    o = GeoOrigin(*HOME)
    wp1 = o.to_global(100.0, 0.0, 50.0)
    wp2 = o.to_global(100.0, 200.0, 60.0)
    return {
        "fileType": "Plan",
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "groundStation": "QGroundControl",
        "mission": {
            "cruiseSpeed": 15,
            "firmwareType": 12,
            "globalPlanAltitudeMode": 1,
            "hoverSpeed": 5,
            "items": [
                {
                    "AMSLAltAboveTerrain": None,
                    "Altitude": 50,
                    "AltitudeMode": 1,
                    **simple(22, 3, [15, 0, 0, None, HOME[0], HOME[1], 50], jump=1),
                },
                simple(178, 2, [1, 8, -1, 0, 0, 0, 0], jump=2),
                simple(16, 3, [0, 0, 0, None, wp1[0], wp1[1], 50], jump=3),
                simple(16, 3, [10, 0, 0, None, wp2[0], wp2[1], 60], jump=4),
                simple(20, 2, [0, 0, 0, 0, 0, 0, 0], jump=5),
            ],
            "plannedHomePosition": HOME,
            "vehicleType": 2,
            "version": 2,
        },
        "rallyPoints": {"points": [[47.39760401, 8.5509154, 50]], "version": 2},
        "version": 1,
    }


def test_a_qgc_plan_reads_as_the_mission_it_describes():
    plan = loads_plan(json.dumps(qgc_plan()), source="zurich.plan")
    m = plan.mission
    assert m.name == "zurich" and m.origin == GeoOrigin(*HOME)
    assert m.start_m == (0.0, 0.0, 0.0)  # the first positional item is a takeoff: on the ground
    pos = [w.position_m for w in m.waypoints]
    assert pos[0] == (0.0, 0.0, 50.0)  # the takeoff climbs from home
    assert math.dist(pos[1], (100.0, 0.0, 50.0)) < 1e-9
    assert math.dist(pos[2], (100.0, 200.0, 60.0)) < 1e-9 and m.waypoints[2].hold_s == 10.0
    assert pos[3:] == [(0.0, 0.0, 60.0), (0.0, 0.0, 0.0)]  # RTL
    assert [w.seq for w in m.waypoints] == [1, 3, 4, 5, 5]
    assert [i.seq for i in plan.ignored] == [2]  # DO_CHANGE_SPEED
    assert plan.cruise_speed_m_s == 15.0 and plan.hover_speed_m_s == 5.0
    assert plan.firmware_type == 12 and plan.vehicle_type == 2
    assert "ignored, the physics decides the speed" in plan.notes[0]
    assert any("rallyPoints (1 points)" in n for n in plan.notes)
    assert m.external_force_n is None and m.comm_power_w == 0.0 and m.dlc_source_m is None


def test_plan_items_are_mission_items_for_an_upload():
    plan = loads_plan(json.dumps(qgc_plan()))
    home, takeoff = plan.items[0], plan.items[1]
    assert home.seq == 0 and home.x == round(HOME[0] * 1e7) and home.z == HOME[2]
    assert takeoff.seq == 1 and takeoff.command == MAV_CMD_NAV_TAKEOFF and takeoff.current == 1
    assert math.isnan(takeoff.param4) and takeoff.z == 50.0
    assert [i.seq for i in plan.items] == list(range(6))


def test_a_template_supplies_what_a_plan_lacks():
    t = builtin_mission("paper")
    m = loads_plan(json.dumps(qgc_plan()), template=t).mission
    assert m.origin == GeoOrigin(*HOME) and m.start_m == t.start_m
    assert m.external_force_n == t.external_force_n and m.name == t.name


@pytest.mark.parametrize("name", ["paper", "survey"])
def test_dumps_plan_reads_back_to_the_same_waypoints(name):
    m = builtin_mission(name)
    back = loads_plan(dumps_plan(m)).mission
    assert back.origin == m.origin and len(back.waypoints) == len(m.waypoints)
    for a, b in zip(m.waypoints, back.waypoints, strict=True):
        assert math.dist(a.position_m, b.position_m) < 1e-6
        assert a.hold_s == b.hold_s


def test_dumps_plan_writes_what_the_qgc_loader_requires():
    plan = json.loads(dumps_plan(builtin_mission("paper")))
    assert plan["fileType"] == "Plan" and plan["version"] == 1 and "groundStation" in plan
    assert plan["geoFence"]["version"] == 2 and plan["rallyPoints"]["version"] == 2
    mission = plan["mission"]
    assert mission["version"] == 2 and isinstance(mission["firmwareType"], int)
    assert len(mission["plannedHomePosition"]) == 3
    (item,) = mission["items"]
    assert item["type"] == "SimpleItem" and item["command"] == MAV_CMD_NAV_WAYPOINT
    assert item["frame"] == 3 and item["autoContinue"] is True and len(item["params"]) == 7
    assert item["params"][0] == 20.0 and item["params"][3] is None  # hold; yaw unset


def _bundled(name):
    return resources.files("uav_energy") / "data" / "missions" / name


def test_the_bundled_survey_plan_is_the_survey():
    toml_mission = builtin_mission("survey")
    plan = load_plan(str(_bundled("survey.plan"))).mission
    assert plan.start_m == toml_mission.start_m == (0.0, 0.0, 40.0)
    for a, b in zip(toml_mission.waypoints, plan.waypoints, strict=True):
        assert math.dist(a.position_m, b.position_m) < 1e-6 and a.hold_s == b.hold_s
    assert len(plan.waypoints) == len(toml_mission.waypoints) == 48


def test_the_bundled_survey_plan_is_what_dumps_plan_writes():
    text = _bundled("survey.plan").read_text(encoding="utf-8")
    assert text == dumps_plan(builtin_mission("survey")), (
        "regenerate: dumps_plan(builtin_mission('survey')) > src/uav_energy/data/missions/survey.plan"
    )


def _broken(edit):
    plan = copy.deepcopy(qgc_plan())
    edit(plan)
    return json.dumps(plan, indent=4)


def _set(path, value):
    def edit(plan):
        obj = plan
        for p in path[:-1]:
            obj = obj[p]
        obj[path[-1]] = value

    return edit


def _delete(path):
    def edit(plan):
        obj = plan
        for p in path[:-1]:
            obj = obj[p]
        del obj[path[-1]]

    return edit


SURVEY = {
    "TransectStyleComplexItem": {},
    "angle": 0,
    "complexItemType": "survey",
    "polygon": [[47.39, 8.54], [47.40, 8.54], [47.40, 8.55]],
    "type": "ComplexItem",
    "version": 4,
}

BROKEN = [
    # (what, text, expected fragments of the message)
    (
        "not JSON",
        '{\n  "fileType": "Plan",\n  "version": 1,\n  oops\n}',
        ["line 4", "column 3", "not valid JSON"],
    ),
    ("not an object", "[1, 2]", ["top level must be a JSON object"]),
    ("wrong fileType", _broken(_set(["fileType"], "Mission")), ["key 'fileType'", "Mission"]),
    ("missing fileType", _broken(_delete(["fileType"])), ["key 'fileType'", "missing"]),
    ("wrong version", _broken(_set(["version"], 2)), ["key 'version'"]),
    ("missing mission", _broken(_delete(["mission"])), ["key 'mission'"]),
    ("wrong mission version", _broken(_set(["mission", "version"], 1)), ["key 'mission.version'"]),
    (
        "missing firmwareType",
        _broken(_delete(["mission", "firmwareType"])),
        ["key 'mission.firmwareType'"],
    ),
    ("missing items", _broken(_delete(["mission", "items"])), ["key 'mission.items'"]),
    (
        "missing home",
        _broken(_delete(["mission", "plannedHomePosition"])),
        ["key 'mission.plannedHomePosition'"],
    ),
    (
        "home too short",
        _broken(_set(["mission", "plannedHomePosition"], [47.0, 8.0])),
        ["key 'mission.plannedHomePosition'"],
    ),
    (
        "home off the globe",
        _broken(_set(["mission", "plannedHomePosition"], [97.0, 8.0, 0])),
        ["key 'mission.plannedHomePosition'", "lat_deg"],
    ),
    (
        "speed not a number",
        _broken(_set(["mission", "hoverSpeed"], "fast")),
        ["key 'mission.hoverSpeed'"],
    ),
    (
        "complex item",
        _broken(lambda p: p["mission"]["items"].insert(2, SURVEY)),
        ["item 2", "complex item 'survey'", "convert it to simple waypoints in QGC"],
    ),
    (
        "unknown item type",
        _broken(_set(["mission", "items", 1, "type"], "Fancy")),
        ["item 1", "key 'type'"],
    ),
    (
        "item without type",
        _broken(_delete(["mission", "items", 1, "type"])),
        ["item 1", "key 'type'"],
    ),
    (
        "item without command",
        _broken(_delete(["mission", "items", 2, "command"])),
        ["item 2", "key 'command'"],
    ),
    (
        "params not 7",
        _broken(_set(["mission", "items", 2, "params"], [0, 0, 0])),
        ["item 2", "key 'params'"],
    ),
    (
        "param not a number",
        _broken(_set(["mission", "items", 2, "params", 4], "north")),
        ["item 2", "key 'params[4]'"],
    ),
    (
        "autoContinue not a bool",
        _broken(_set(["mission", "items", 2, "autoContinue"], 1)),
        ["item 2", "key 'autoContinue'"],
    ),
    (
        "null latitude",
        _broken(_set(["mission", "items", 2, "params", 4], None)),
        ["item 2", "key 'params[4]'", "latitude"],
    ),
    (
        "latitude out of range",
        _broken(_set(["mission", "items", 3, "params", 4], 91.0)),
        ["item 3", "latitude"],
    ),
    (
        "longitude out of range",
        _broken(_set(["mission", "items", 3, "params", 5], -181.0)),
        ["item 3", "longitude"],
    ),
    (
        "negative hold",
        _broken(_set(["mission", "items", 3, "params", 0], -10)),
        ["item 3", "key 'params[0]'", "hold time"],
    ),
    (
        "terrain frame",
        _broken(_set(["mission", "items", 3, "frame"], 10)),
        ["item 3", "key 'frame'"],
    ),
    (
        "unsupported nav",
        _broken(_set(["mission", "items", 3, "command"], 17)),
        ["item 3", "NAV_LOITER_UNLIM"],
    ),
    ("nothing to fly", _broken(_set(["mission", "items"], [])), ["no waypoint"]),
]


@pytest.mark.parametrize(("what", "text", "fragments"), BROKEN, ids=[b[0] for b in BROKEN])
def test_broken_plans_name_the_file_and_the_key_or_item(tmp_path, what, text, fragments):
    f = tmp_path / "broken.plan"
    f.write_text(text, encoding="utf-8")
    with pytest.raises(MissionError) as err:
        load_plan(f)
    message = str(err.value)
    assert message.startswith(f"{f}: "), message
    for fragment in fragments:
        assert fragment in message, message
    assert "\n" not in message


def test_a_complex_item_error_says_how_to_convert():
    with pytest.raises(MissionError) as err:
        loads_plan(_broken(lambda p: p["mission"]["items"].insert(0, SURVEY)))
    assert err.value.item == 0 and "download it back" in (err.value.hint or "")


def test_a_plan_of_a_hand_made_mission_round_trips(tmp_path):
    m = Mission(
        "hand",
        GeoOrigin(-33.8688, 151.2093, 3.5),
        (0.0, 0.0, 12.0),
        (Waypoint((-300.25, 1200.5, 12.0), 2.5), Waypoint((0.0, 0.0, 80.0), 0.0)),
    )
    f = tmp_path / "hand.plan"
    f.write_text(dumps_plan(m), encoding="utf-8")
    back = load_plan(f).mission
    assert back.name == "hand" and back.start_m == m.start_m
    for a, b in zip(m.waypoints, back.waypoints, strict=True):
        assert math.dist(a.position_m, b.position_m) < 1e-6 and a.hold_s == b.hold_s


def test_auto_continue_false_is_noted_and_flown_through():
    text = _broken(_set(["mission", "items", 2, "autoContinue"], False))
    plan = loads_plan(text)
    assert any("item 2: autoContinue is false" in n for n in plan.notes)
    assert plan.items[3].autocontinue == 0 and len(plan.mission.waypoints) == 5
