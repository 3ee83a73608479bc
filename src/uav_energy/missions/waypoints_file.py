"""Mission Planner / ArduPilot ``.waypoints`` files (the ``QGC WPL 110`` text format).

The first line is ``QGC WPL 110``; then one mission item per line, its 12 fields separated
by tabs (any whitespace is accepted)::

    INDEX  CURRENT  FRAME  COMMAND  PARAM1  PARAM2  PARAM3  PARAM4  LAT  LON  ALT  AUTOCONTINUE

Item 0 is home (Mission Planner and MAVProxy write it there: NAV_WAYPOINT, usually in the
absolute frame with the altitude AMSL): its latitude, longitude and altitude are the
origin. The items are read with float-degree coordinates by the same rules as a .plan and
as MAVLink items (:mod:`uav_energy.missions.commands`): waypoint, loiter time and turns,
takeoff, land, RTL, DO_JUMP followed; other DO_* and CONDITION_* listed as ignored. Like a
.plan, the file has no start position, forces, communication or DLC: the vehicle starts on
the ground at home if the first positional item is a takeoff, else hovering above home at
the altitude of the first waypoint (or loiter).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from uav_energy.errors import MissionError
from uav_energy.missions.commands import GeoItem, IgnoredItem, start_position_m
from uav_energy.missions.geo import GeoOrigin
from uav_energy.missions.items import (
    MAV_CMD_NAV_WAYPOINT,
    MissionItem,
    mission_item_from_floats,
)
from uav_energy.missions.mission import Mission, import_geo_items
from uav_energy.missions.waypoint import Waypoint

HEADER = "QGC WPL 110"
FIELDS = 12


@dataclass(frozen=True)
class WaypointsFile:
    """What a .waypoints file gives: the mission, and a note for each item not flown."""

    mission: Mission
    ignored: tuple[IgnoredItem, ...]
    notes: tuple[str, ...]
    items: tuple[MissionItem, ...] = ()
    """Every line's item (home in item 0) as MISSION_ITEM_INT, for an upload."""


def _number(src: str, line: int, column: str, text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise MissionError(src, f"{column} must be a number, got {text!r}", line=line) from None


def _integer(src: str, line: int, column: str, text: str) -> int:
    try:
        return int(text, 10)
    except ValueError:
        raise MissionError(
            src, f"{column} must be a whole number, got {text!r}", line=line
        ) from None


def _items(text: str, src: str) -> tuple[list[GeoItem], list[MissionItem], list[str]]:
    lines = text.splitlines()
    if not lines or lines[0].strip() != HEADER:
        first = lines[0].strip() if lines else ""
        raise MissionError(
            src, f"not a .waypoints file: the first line must be {HEADER!r}, got {first!r}", line=1
        )
    items: list[GeoItem] = []
    mission_items: list[MissionItem] = []
    notes: list[str] = []
    for n, raw in enumerate(lines[1:], start=2):
        if not raw.strip():
            continue
        cols = raw.split()
        if len(cols) != FIELDS:
            raise MissionError(
                src,
                f"a mission item has {FIELDS} fields (index, current, frame, command, "
                f"param1..4, lat, lon, alt, autocontinue), got {len(cols)}",
                line=n,
            )
        index = _integer(src, n, "the index", cols[0])
        if index != len(items):
            raise MissionError(
                src,
                f"items must be numbered 0, 1, 2 ... in order: expected {len(items)}, got {index}",
                line=n,
            )
        frame = _integer(src, n, "the frame", cols[2])
        command = _integer(src, n, "the command", cols[3])
        p = [_number(src, n, f"param{k}", cols[3 + k]) for k in range(1, 5)]
        lat, lon, alt = (
            _number(src, n, name, c)
            for name, c in zip(("lat", "lon", "alt"), cols[8:11], strict=True)
        )
        auto = _integer(src, n, "autocontinue", cols[11]) != 0
        if not auto:
            notes.append(
                f"item {index}: autocontinue is 0 (the vehicle would wait there); flown as if 1"
            )
        items.append(GeoItem(index, index, command, frame, p[0], lat, lon, alt, p[1], p[2]))
        mission_items.append(
            mission_item_from_floats(index, command, frame, [*p, lat, lon, alt], auto)
        )
    if not items:
        raise MissionError(src, "no mission items (not even home in item 0)")
    return items, mission_items, notes


def _origin(src: str, home: GeoItem) -> GeoOrigin:
    if home.command != MAV_CMD_NAV_WAYPOINT:
        raise MissionError(
            src,
            f"item 0 must be home (a NAV_WAYPOINT, as Mission Planner writes it), got command {home.command}",
            item=0,
        )
    if not all(math.isfinite(v) for v in (home.lat_deg, home.lon_deg, home.alt_m)):
        raise MissionError(
            src, "home (item 0) must have a finite latitude, longitude and altitude", item=0
        )
    try:
        return GeoOrigin(home.lat_deg, home.lon_deg, home.alt_m)
    except MissionError as err:
        raise MissionError(src, f"home: {err.reason}", item=0) from None


def loads_waypoints(text: str, *, source: str = "<string>") -> WaypointsFile:
    """A mission from .waypoints text; ``source`` names it in errors (see the module)."""
    src = source
    items, mission_items, notes = _items(text, src)
    origin = _origin(src, items[0])
    start = start_position_m(items, origin=origin, source=src, home=True)
    if start is None:
        raise MissionError(src, "no waypoint, loiter or takeoff to start from (only home)")
    template = Mission(Path(src).stem or "waypoints", origin, start, (Waypoint(start),))
    result = import_geo_items(items, template=template, source=src, home=True)
    notes += [*result.notes, *(f"ignored {ig.describe()}" for ig in result.ignored)]
    return WaypointsFile(result.mission, result.ignored, tuple(notes), tuple(mission_items))


def load_waypoints(path: str | Path) -> WaypointsFile:
    """A mission from a .waypoints file; errors name the file and the line or item."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as err:
        raise MissionError(str(p), f"cannot read file: {err.strerror}") from None
    except UnicodeDecodeError:
        raise MissionError(str(p), "not a .waypoints file: not UTF-8 text") from None
    return loads_waypoints(text, source=str(p))
