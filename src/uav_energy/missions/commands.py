"""What MAVLink mission commands mean for the flight: items -> waypoints.

The same reading serves MAVLink items (after an upload from a ground station) and QGC
.plan files, through :class:`GeoItem`: a mission item with its coordinates in float
degrees, as MISSION_ITEM and .plan ``params`` carry them (MISSION_ITEM_INT's degE7
would round a .plan's coordinates to 1.1 cm).

Commands, for a multicopter that starts airborne at ``start_m`` (kept simple, stated):

- item 0 is home (ArduPilot's convention) when its seq is 0, it is a NAV_WAYPOINT and
  either its frame is absolute (GLOBAL / GLOBAL_INT) or its altitude is 0; it is
  skipped. ``home=True/False`` forces the decision.
- NAV_WAYPOINT (16), NAV_LOITER_TIME (19): fly to x/y/z and hover param1 seconds.
  Latitude = longitude = 0 means "here" (ArduPilot's convention): only the altitude
  changes.
- NAV_TAKEOFF (22): climb (or descend) vertically to its altitude where the vehicle is
  (ArduCopter ignores a takeoff's latitude/longitude). A takeoff to the current altitude
  does nothing and is reported as ignored: the vehicle starts airborne.
- NAV_RETURN_TO_LAUNCH (20): fly to above the origin at the current altitude, then
  descend to up = 0. ArduPilot's RTL_ALT climb and loiter are not modelled.
- NAV_LAND (21): descend to up = 0 where the vehicle is, or, if it gives a latitude/
  longitude, fly there at the current altitude first. Its altitude is ignored.
- RTL and LAND end the mission: later items are reported as ignored.
- Non-navigation commands (DO_*, CONDITION_*) are ignored and reported; DO_JUMP is not
  followed (the mission is flown once, in order). Other navigation commands (loiter
  unlimited or turns, splines, VTOL, delay ...) raise :class:`MissionError`.

Positional items must use a global frame: relative altitude (GLOBAL_RELATIVE_ALT,
3 or 6) or AMSL (GLOBAL, 0 or 5: up = z - the origin's AMSL altitude). NaN/inf
coordinates, latitudes outside [-90, 90], longitudes outside [-180, 180], altitudes more
than 100 km above or below home and negative or non-finite hold times raise
:class:`MissionError` naming the item.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from uav_energy.errors import MissionError
from uav_energy.missions.geo import GeoOrigin, Vector3
from uav_energy.missions.items import (
    MAV_CMD_NAV_LAND,
    MAV_CMD_NAV_LOITER_TIME,
    MAV_CMD_NAV_RETURN_TO_LAUNCH,
    MAV_CMD_NAV_TAKEOFF,
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL,
    MAV_FRAME_GLOBAL_INT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    MissionItem,
)
from uav_energy.missions.waypoint import MAX_ALTITUDE_M, MAX_HOLD_S, Waypoint

MAV_CMD_NAV_LAST = 95
"""Commands up to this one are navigation commands (common.xml)."""
_NAV_BEYOND_LAST = frozenset({213, 42702, 42703})  # NAV_SET_YAW_SPEED, ArduPilot script/attitude

COMMAND_NAMES: dict[int, str] = {
    16: "NAV_WAYPOINT",
    17: "NAV_LOITER_UNLIM",
    18: "NAV_LOITER_TURNS",
    19: "NAV_LOITER_TIME",
    20: "NAV_RETURN_TO_LAUNCH",
    21: "NAV_LAND",
    22: "NAV_TAKEOFF",
    31: "NAV_LOITER_TO_ALT",
    82: "NAV_SPLINE_WAYPOINT",
    84: "NAV_VTOL_TAKEOFF",
    85: "NAV_VTOL_LAND",
    93: "NAV_DELAY",
    112: "CONDITION_DELAY",
    115: "CONDITION_YAW",
    177: "DO_JUMP",
    178: "DO_CHANGE_SPEED",
    179: "DO_SET_HOME",
    183: "DO_SET_SERVO",
    201: "DO_SET_ROI",
    203: "DO_DIGICAM_CONTROL",
    205: "DO_MOUNT_CONTROL",
    206: "DO_SET_CAM_TRIGG_DIST",
    2000: "IMAGE_START_CAPTURE",
}

SUPPORTED_NAV = (
    MAV_CMD_NAV_WAYPOINT,
    MAV_CMD_NAV_LOITER_TIME,
    MAV_CMD_NAV_TAKEOFF,
    MAV_CMD_NAV_RETURN_TO_LAUNCH,
    MAV_CMD_NAV_LAND,
)
_RELATIVE_FRAMES = (MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
_AMSL_FRAMES = (MAV_FRAME_GLOBAL, MAV_FRAME_GLOBAL_INT)


def command_name(command: int) -> str:
    """``MAV_CMD_<name> (<number>)`` where the name is known, else the number."""
    name = COMMAND_NAMES.get(command)
    return f"MAV_CMD_{name} ({command})" if name else f"command {command}"


def is_nav_command(command: int) -> bool:
    """True for navigation commands (they move the vehicle or hold it), as ArduPilot counts."""
    return 16 <= command <= MAV_CMD_NAV_LAST or command in _NAV_BEYOND_LAST


@dataclass(frozen=True)
class GeoItem:
    """A mission item with float-degree coordinates; only what the reading needs.

    ``item``: how errors name it (the seq of a MAVLink item, the index in a .plan's
    ``mission.items``); ``seq``: the MAVLink sequence number it has (or would have).
    """

    item: int
    seq: int
    command: int
    frame: int
    param1: float
    lat_deg: float
    lon_deg: float
    alt_m: float

    @staticmethod
    def from_mission_item(m: MissionItem) -> GeoItem:
        """x, y in degE7 -> degrees (for non-positional commands they are just numbers)."""
        return GeoItem(
            item=m.seq,
            seq=m.seq,
            command=m.command,
            frame=m.frame,
            param1=float(m.param1),
            lat_deg=float(m.x) / 1.0e7,
            lon_deg=float(m.y) / 1.0e7,
            alt_m=float(m.z),
        )


@dataclass(frozen=True)
class IgnoredItem:
    """An item that does not change the flight, and why."""

    seq: int
    command: int
    reason: str

    def describe(self) -> str:
        return f"item {self.seq} ({command_name(self.command)}): {self.reason}"


@dataclass(frozen=True)
class Route:
    """The waypoints a list of items flies, what was ignored, and whether item 0 was home."""

    waypoints: tuple[Waypoint, ...]
    ignored: tuple[IgnoredItem, ...]
    home_skipped: bool


def is_home_item(item: GeoItem) -> bool:
    """ArduPilot's home in slot 0: seq 0, NAV_WAYPOINT, absolute frame or altitude 0."""
    return (
        item.seq == 0
        and item.command == MAV_CMD_NAV_WAYPOINT
        and (item.frame in _AMSL_FRAMES or item.alt_m == 0.0)
    )


class _Reader:
    """Walks the items, keeping the vehicle's position."""

    def __init__(self, origin: GeoOrigin, start_m: Vector3, source: str) -> None:
        self.origin = origin
        self.pos = start_m
        self.source = source
        self.waypoints: list[Waypoint] = []
        self.ignored: list[IgnoredItem] = []

    def fail(self, it: GeoItem, reason: str, key: str | None = None) -> MissionError:
        return MissionError(
            self.source, f"{command_name(it.command)}: {reason}", item=it.item, key=key
        )

    def go(
        self, it: GeoItem, target: Vector3, hold_s: float = 0.0, *, skip_still: bool = False
    ) -> None:
        if skip_still and target == self.pos and hold_s == 0.0:
            return
        self.waypoints.append(Waypoint(target, hold_s, None, it.seq))
        self.pos = target

    def hold(self, it: GeoItem) -> float:
        h = it.param1
        if not (math.isfinite(h) and 0.0 <= h <= MAX_HOLD_S):
            raise self.fail(
                it,
                f"hold time must be a finite number >= 0 and <= {MAX_HOLD_S:g} s, got {h!r}",
                "param1",
            )
        return h

    def altitude(self, it: GeoItem) -> float:
        if not math.isfinite(it.alt_m):
            raise self.fail(it, f"altitude must be finite, got {it.alt_m!r}", "z")
        if it.frame in _RELATIVE_FRAMES:
            up = it.alt_m
        elif it.frame in _AMSL_FRAMES:
            up = it.alt_m - self.origin.alt_amsl_m
        else:
            raise self.fail(
                it,
                f"frame {it.frame} is not supported (use GLOBAL_RELATIVE_ALT 3/6 or GLOBAL 0/5)",
                "frame",
            )
        if abs(up) > MAX_ALTITUDE_M:
            raise self.fail(
                it,
                f"altitude must be within +/-{MAX_ALTITUDE_M:g} m of home, got {it.alt_m!r}",
                "z",
            )
        return up

    def horizontal(self, it: GeoItem) -> tuple[float, float] | None:
        """(east, north) of the item's latitude/longitude; None for 0/0 (= here)."""
        lat, lon = it.lat_deg, it.lon_deg
        if not (math.isfinite(lat) and math.isfinite(lon)):
            raise self.fail(it, f"latitude/longitude must be finite, got {lat!r}, {lon!r}", "x")
        if not -90.0 <= lat <= 90.0:
            raise self.fail(it, f"latitude must be in [-90, 90] deg, got {lat!r}", "x")
        if not -180.0 <= lon <= 180.0:
            raise self.fail(it, f"longitude must be in [-180, 180] deg, got {lon!r}", "y")
        if lat == 0.0 and lon == 0.0:
            return None
        east, north, _ = self.origin.to_local(lat, lon, 0.0)
        return (east, north)

    def read(self, it: GeoItem) -> str | None:
        """Fly one item; return the command's name if it ends the mission."""
        cmd = it.command
        if cmd in (MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_LOITER_TIME):
            hold_s = self.hold(it)
            up = self.altitude(it)
            en = self.horizontal(it) or self.pos[:2]
            self.go(it, (en[0], en[1], up), hold_s)
        elif cmd == MAV_CMD_NAV_TAKEOFF:
            target = (self.pos[0], self.pos[1], self.altitude(it))
            if target == self.pos:
                self.ignored.append(
                    IgnoredItem(
                        it.seq, cmd, "takeoff to the current altitude: the vehicle starts airborne"
                    )
                )
            self.go(it, target, skip_still=True)
        elif cmd == MAV_CMD_NAV_RETURN_TO_LAUNCH:
            self.go(it, (0.0, 0.0, self.pos[2]), skip_still=True)
            self.go(it, (0.0, 0.0, 0.0), skip_still=True)
            return "NAV_RETURN_TO_LAUNCH"
        elif cmd == MAV_CMD_NAV_LAND:
            land_at = self.horizontal(it)
            if land_at is not None:
                self.go(it, (land_at[0], land_at[1], self.pos[2]), skip_still=True)
            self.go(it, (self.pos[0], self.pos[1], 0.0), skip_still=True)
            return "NAV_LAND"
        elif is_nav_command(cmd):
            supported = ", ".join(COMMAND_NAMES[c] for c in SUPPORTED_NAV)
            raise self.fail(
                it, f"navigation command not supported (supported: {supported})", "command"
            )
        else:
            reason = (
                "not followed: the mission is flown once, in order"
                if cmd == 177
                else "not a navigation command"
            )
            self.ignored.append(IgnoredItem(it.seq, cmd, reason))
        return None


def read_route(
    items: Sequence[GeoItem],
    *,
    origin: GeoOrigin,
    start_m: Vector3,
    source: str,
    home: bool | None = None,
) -> Route:
    """The waypoints ``items`` fly from ``start_m``; see the module docstring for the rules."""
    items = list(items)
    home_skipped = bool(items) and (is_home_item(items[0]) if home is None else home)
    reader = _Reader(origin, start_m, source)
    ended_by: str | None = None
    for it in items[1:] if home_skipped else items:
        if ended_by is not None:
            reader.ignored.append(
                IgnoredItem(it.seq, it.command, f"after {ended_by}, which ends the mission")
            )
            continue
        ended_by = reader.read(it)
    if not reader.waypoints:
        raise MissionError(
            source,
            "no waypoint to fly (a mission needs a NAV_WAYPOINT, LOITER_TIME, TAKEOFF, LAND or RTL that moves the vehicle)",
        )
    return Route(tuple(reader.waypoints), tuple(reader.ignored), home_skipped)


def first_altitude_m(
    items: Sequence[GeoItem], *, origin: GeoOrigin, source: str, home: bool | None = None
) -> float | None:
    """Altitude above home of the first positional item (waypoint, loiter, takeoff), if any."""
    items = list(items)
    if items and (is_home_item(items[0]) if home is None else home):
        items = items[1:]
    for it in items:
        if it.command in (MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_LOITER_TIME, MAV_CMD_NAV_TAKEOFF):
            return _Reader(origin, (0.0, 0.0, 0.0), source).altitude(it)
    return None
