"""QGroundControl .plan files (JSON, docs.qgroundcontrol.com "Plan File Format").

Read: ``fileType`` must be "Plan" and ``version`` 1; ``mission`` must have ``version``
2, ``firmwareType``, ``plannedHomePosition`` [lat, lon, alt AMSL] (the origin) and
``items``. Each SimpleItem (``command``, ``frame``, ``params[7]``, ``autoContinue``,
optional ``doJumpId``) is a MAVLink mission item; its seq is its index + 1 (QGC numbers
home 0). A DO_JUMP's param1 names its target by ``doJumpId``, which QGC turns into the
target's seq on upload; so is it here (QGC numbers ``doJumpId`` 1, 2 ... as the seqs
when the plan has no complex item, and a plan without them is read by seq). The items are read with float-degree coordinates by the same rules as
:meth:`Mission.from_items` (:mod:`uav_energy.missions.commands`), so a .plan keeps its
full precision; :attr:`PlanFile.items` has them as MISSION_ITEM_INT (degE7) for an
upload. A ComplexItem (survey, corridor or structure scan) is rejected: QGC expands it
into waypoints only when uploading. ``cruiseSpeed``/``hoverSpeed`` are reported and
ignored (the physics decides the speed), as are ``geoFence`` and ``rallyPoints``.

A .plan has no start position, forces, communication or DLC. Without a template the
mission starts hovering above home at the altitude of the first waypoint (or takeoff or
loiter), with no external force, no communication load and no DLC, named after the
file; with a ``template`` everything but the origin and the waypoints comes from it.

Write: :func:`dumps_plan` gives a plan QGC opens (the keys its loader requires:
``groundStation``, ``geoFence`` and ``rallyPoints`` included) with one NAV_WAYPOINT per
waypoint in MAV_FRAME_GLOBAL_RELATIVE_ALT, hold time in param1, and reads back to the
same waypoints (to 1e-9 m).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from uav_energy.errors import MissionError
from uav_energy.missions.commands import GeoItem, IgnoredItem, start_position_m
from uav_energy.missions.geo import GeoOrigin
from uav_energy.missions.items import (
    MAV_CMD_DO_JUMP,
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL,
    MAV_FRAME_GLOBAL_INT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    MissionItem,
    mission_item_from_floats,
)
from uav_energy.missions.mission import DEG_E7, Mission, import_geo_items
from uav_energy.missions.waypoint import Waypoint

PLAN_FILE_VERSION = 1
PLAN_MISSION_VERSION = 2
MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MAV_TYPE_QUADROTOR = 2
QGC_ALTITUDE_MODE_RELATIVE = 1
_GLOBAL_FRAMES = (
    MAV_FRAME_GLOBAL,
    MAV_FRAME_GLOBAL_INT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
)
_PLAN_KEYS = {
    "param1": "params[0]",
    "param2": "params[1]",
    "param3": "params[2]",
    "x": "params[4]",
    "y": "params[5]",
    "z": "params[6]",
}
"""MAVLink field -> the .plan key holding it, for errors."""
_COMPLEX_HINT = (
    "QGC has no 'convert' button: upload the plan to a vehicle (or SITL), download it "
    "back and save it; the survey comes back as simple waypoints"
)


@dataclass(frozen=True)
class PlanFile:
    """What a .plan file gives: the mission, its items for an upload, and notes.

    ``items``: home (seq 0) and every SimpleItem, as MISSION_ITEM_INT. ``notes``: one
    line each for what was read but not used (speeds, ignored items, fence, rally).
    """

    mission: Mission
    items: tuple[MissionItem, ...]
    firmware_type: int
    vehicle_type: int | None
    cruise_speed_m_s: float | None
    hover_speed_m_s: float | None
    ignored: tuple[IgnoredItem, ...]
    notes: tuple[str, ...]


_KINDS: dict[str, Any] = {
    "an object": lambda v: isinstance(v, dict),
    "an array": lambda v: isinstance(v, list),
    "a string": lambda v: isinstance(v, str),
    "an integer": lambda v: isinstance(v, int) and not isinstance(v, bool),
    "a number": lambda v: isinstance(v, int | float) and not isinstance(v, bool),
    "true or false": lambda v: isinstance(v, bool),
}


def _check(src: str, value: Any, kind: str, *, key: str, item: int | None = None) -> Any:
    if not _KINDS[kind](value):
        raise MissionError(src, f"must be {kind}, got {value!r}", key=key, item=item)
    return value


def _get(src: str, obj: dict[str, Any], key: str, path: str, kind: str) -> Any:
    if key not in obj:
        raise MissionError(src, "missing (required)", key=f"{path}{key}")
    return _check(src, obj[key], kind, key=f"{path}{key}")


def _param(value: Any) -> float:
    """A params[] entry: number, or null = NaN (as QGC writes an unset parameter)."""
    return math.nan if value is None else float(value)


def _simple_item(src: str, i: int, obj: dict[str, Any]) -> tuple[GeoItem, MissionItem, bool]:
    fields = (("command", "an integer"), ("frame", "an integer"), ("params", "an array"))
    for key, kind in (*fields, ("autoContinue", "true or false")):
        if key not in obj:
            raise MissionError(src, "missing (required in a SimpleItem)", key=key, item=i)
        _check(src, obj[key], kind, key=key, item=i)
    params = obj["params"]
    if len(params) != 7:
        raise MissionError(src, f"must hold 7 values, got {len(params)}", key="params", item=i)
    for j, v in enumerate(params):
        if v is not None:
            _check(src, v, "a number", key=f"params[{j}]", item=i)
    p = [_param(v) for v in params]
    command, frame = obj["command"], obj["frame"]
    geo = GeoItem(i, i + 1, command, frame, p[0], p[4], p[5], p[6], p[1], p[2])
    auto = obj["autoContinue"]
    return geo, mission_item_from_floats(i + 1, command, frame, p, auto), auto


def _parse(text: str, src: str) -> dict[str, Any]:
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise MissionError(
            src, f"not valid JSON: {err.msg} (column {err.colno})", line=err.lineno
        ) from None
    except RecursionError:  # the decoder recurses once per level: thousands of [[[[ ...
        raise MissionError(
            src, "not a plan: its JSON is nested too deeply to read (a plan is a few levels deep)"
        ) from None
    if not isinstance(data, dict):
        raise MissionError(
            src, f"not a plan: the top level must be a JSON object, got {type(data).__name__}"
        )
    return data


def _origin(src: str, mission: dict[str, Any]) -> GeoOrigin:
    key = "mission.plannedHomePosition"
    home = _get(src, mission, "plannedHomePosition", "mission.", "an array")
    if len(home) != 3 or any(isinstance(v, bool) or not isinstance(v, int | float) for v in home):
        raise MissionError(
            src, f"must be [latitude, longitude, altitude AMSL], got {home!r}", key=key
        )
    try:
        return GeoOrigin(*home)
    except MissionError as err:
        raise MissionError(src, f"{err.key}: {err.reason}", key=key) from None


def loads_plan(text: str, *, source: str = "<string>", template: Mission | None = None) -> PlanFile:
    """A mission from .plan text; ``source`` names it in errors (see the module docstring)."""
    src = source
    data = _parse(text, src)
    file_type = _get(src, data, "fileType", "", "a string")
    if file_type != "Plan":
        raise MissionError(src, f'must be "Plan", got {file_type!r}', key="fileType")
    version = _get(src, data, "version", "", "an integer")
    if version != PLAN_FILE_VERSION:
        raise MissionError(src, f"must be {PLAN_FILE_VERSION}, got {version!r}", key="version")
    mission = _get(src, data, "mission", "", "an object")
    mission_version = _get(src, mission, "version", "mission.", "an integer")
    if mission_version != PLAN_MISSION_VERSION:
        raise MissionError(
            src, f"must be {PLAN_MISSION_VERSION}, got {mission_version!r}", key="mission.version"
        )
    firmware = _get(src, mission, "firmwareType", "mission.", "an integer")
    vehicle = (
        _get(src, mission, "vehicleType", "mission.", "an integer")
        if "vehicleType" in mission
        else None
    )
    speeds = {}
    for key in ("cruiseSpeed", "hoverSpeed"):
        if key in mission:
            speeds[key] = float(_get(src, mission, key, "mission.", "a number"))
    origin = _origin(src, mission)
    raw_items = _get(src, mission, "items", "mission.", "an array")

    geo_items: list[GeoItem] = []
    jump_ids: dict[object, int] = {}
    items = [_home_item(origin)]
    notes: list[str] = []
    for i, obj in enumerate(raw_items):
        if not isinstance(obj, dict):
            raise MissionError(src, f"must be an object, got {obj!r}", item=i)
        if "type" not in obj:
            raise MissionError(
                src, "missing (required: SimpleItem or ComplexItem)", key="type", item=i
            )
        kind = _check(src, obj["type"], "a string", key="type", item=i)
        if kind == "ComplexItem":
            what = obj.get("complexItemType", "?")
            raise MissionError(
                src,
                f"complex item '{what}' (survey, corridor or structure scan): convert it to simple waypoints in QGC first",
                item=i,
                key="type",
                hint=_COMPLEX_HINT,
            )
        if kind != "SimpleItem":
            raise MissionError(
                src, f'must be "SimpleItem" or "ComplexItem", got {kind!r}', item=i, key="type"
            )
        geo, item, auto = _simple_item(src, i, obj)
        jump_ids[obj.get("doJumpId")] = geo.seq
        geo_items.append(geo)
        items.append(item)
        if not auto:
            notes.append(
                f"item {i}: autoContinue is false (the vehicle would wait there); flown as if true"
            )

    geo_items, items = _jump_targets_as_seqs(geo_items, items, jump_ids)
    try:
        if template is None:
            start = start_position_m(geo_items, origin=origin, source=src, home=False)
            if start is None:
                raise MissionError(
                    src, "no waypoint, loiter or takeoff to start from", key="mission.items"
                )
            template = Mission(Path(src).stem or "plan", origin, start, (Waypoint(start),))
        else:
            template = replace(template, origin=origin)
        result = import_geo_items(geo_items, template=template, source=src, home=False)
    except MissionError as err:
        if err.item is None or err.key not in _PLAN_KEYS:
            raise
        raise MissionError(
            src, err.reason, key=_PLAN_KEYS[err.key], item=err.item, hint=err.hint
        ) from None

    if speeds:
        given = ", ".join(f"{k} {v:g} m/s" for k, v in speeds.items())
        notes.insert(0, f"{given}: ignored, the physics decides the speed")
    notes += [*result.notes, *(f"ignored {ig.describe()}" for ig in result.ignored)]
    notes += _fence_and_rally_notes(src, data)
    return PlanFile(
        mission=result.mission,
        items=tuple(items),
        firmware_type=firmware,
        vehicle_type=vehicle,
        cruise_speed_m_s=speeds.get("cruiseSpeed"),
        hover_speed_m_s=speeds.get("hoverSpeed"),
        ignored=result.ignored,
        notes=tuple(notes),
    )


def _jump_targets_as_seqs(
    geo_items: list[GeoItem], items: list[MissionItem], jump_ids: dict[object, int]
) -> tuple[list[GeoItem], list[MissionItem]]:
    """DO_JUMP targets from ``doJumpId`` to seq, as QGC converts them on upload (a target
    that is no item's doJumpId is kept: the reader names it)."""
    out_geo, out_items = list(geo_items), list(items)
    for k, geo in enumerate(geo_items):
        if geo.command != MAV_CMD_DO_JUMP or geo.param1 not in jump_ids:
            continue
        seq = float(jump_ids[geo.param1])
        out_geo[k] = replace(geo, param1=seq)
        out_items[k + 1] = replace(items[k + 1], param1=seq)  # items[0] is home
    return out_geo, out_items


def _fence_and_rally_notes(src: str, data: dict[str, Any]) -> list[str]:
    notes = []
    for key, parts in (("geoFence", ("circles", "polygons")), ("rallyPoints", ("points",))):
        if key not in data:
            continue
        obj = _get(src, data, key, "", "an object")
        counts = {p: len(obj[p]) for p in parts if isinstance(obj.get(p), list) and obj[p]}
        if counts:
            listed = ", ".join(f"{n} {p}" for p, n in counts.items())
            notes.append(f"{key} ({listed}): not used")
    return notes


def load_plan(path: str | Path, *, template: Mission | None = None) -> PlanFile:
    """A mission from a QGC .plan file; errors name the file and the key or item."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as err:
        raise MissionError(str(p), f"cannot read file: {err.strerror}") from None
    return loads_plan(text, source=str(p), template=template)


def _home_item(origin: GeoOrigin) -> MissionItem:
    return MissionItem(
        seq=0,
        command=MAV_CMD_NAV_WAYPOINT,
        frame=MAV_FRAME_GLOBAL_INT,
        x=round(origin.lat_deg * DEG_E7),
        y=round(origin.lon_deg * DEG_E7),
        z=origin.alt_amsl_m,
    )


def dumps_plan(
    mission: Mission, *, cruise_speed_m_s: float = 15.0, hover_speed_m_s: float = 5.0
) -> str:
    """A QGC .plan of ``mission``'s waypoints (ArduPilot quadrotor); speeds are QGC's defaults.

    Only the origin (plannedHomePosition) and the waypoints (position, hold time) are in
    a .plan; the start, forces, communication and DLC are not.
    """
    o = mission.origin
    items = []
    for n, wp in enumerate(mission.waypoints, start=1):
        lat, lon, alt = o.to_global(*wp.position_m)
        items.append(
            {
                "AMSLAltAboveTerrain": None,
                "Altitude": alt,
                "AltitudeMode": QGC_ALTITUDE_MODE_RELATIVE,
                "autoContinue": True,
                "command": MAV_CMD_NAV_WAYPOINT,
                "doJumpId": n,
                "frame": MAV_FRAME_GLOBAL_RELATIVE_ALT,
                "params": [wp.hold_s, 0, 0, None, lat, lon, alt],
                "type": "SimpleItem",
            }
        )
    plan = {
        "fileType": "Plan",
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "groundStation": "uav-energy",
        "mission": {
            "cruiseSpeed": cruise_speed_m_s,
            "firmwareType": MAV_AUTOPILOT_ARDUPILOTMEGA,
            "globalPlanAltitudeMode": QGC_ALTITUDE_MODE_RELATIVE,
            "hoverSpeed": hover_speed_m_s,
            "items": items,
            "plannedHomePosition": [o.lat_deg, o.lon_deg, o.alt_amsl_m],
            "vehicleType": MAV_TYPE_QUADROTOR,
            "version": PLAN_MISSION_VERSION,
        },
        "rallyPoints": {"points": [], "version": 2},
        "version": PLAN_FILE_VERSION,
    }
    return json.dumps(plan, indent=4, sort_keys=True, allow_nan=False) + "\n"
