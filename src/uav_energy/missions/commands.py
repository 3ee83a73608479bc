"""What MAVLink mission commands mean for the flight: items -> waypoints.

The same reading serves MAVLink items (after an upload from a ground station) and QGC
.plan files, through :class:`GeoItem`: a mission item with its coordinates in float
degrees, as MISSION_ITEM and .plan ``params`` carry them (MISSION_ITEM_INT's degE7
would round a .plan's coordinates to 1.1 cm).

Commands, for a multicopter (kept simple, stated; docs/planning.md "Mission items"):

- item 0 is home (ArduPilot's convention) when its seq is 0, it is a NAV_WAYPOINT and
  either its frame is absolute (GLOBAL / GLOBAL_INT) or its altitude is 0; it is
  skipped. ``home=True/False`` forces the decision.
- NAV_WAYPOINT (16), NAV_LOITER_TIME (19): fly to x/y/z and hover param1 seconds.
  Latitude = longitude = 0 means "here" (ArduPilot's convention): only the altitude
  changes.
- NAV_LOITER_TURNS (18): fly to its centre, then param1 turns of radius |param3| m
  (negative: counter-clockwise) as time at the radius, :func:`loiter_turns_time_s`: the
  turns' length at :data:`LOITER_SPEED_M_S`, or at ArduCopter's :data:`CIRCLE_RATE_RAD_S`
  on small circles. The six-stage model has no circle flight: the time is priced as a hover
  at the centre (reported in ``notes``).
- NAV_TAKEOFF (22): climb (or descend) vertically to its altitude where the vehicle is
  (ArduCopter ignores a takeoff's latitude/longitude). A mission file whose first
  positional item is a takeoff starts on the ground at home (:func:`start_position_m`), so
  the takeoff is a climb from there; a takeoff to the current altitude does nothing and is
  reported as ignored.
- NAV_RETURN_TO_LAUNCH (20): fly to above the origin at the current altitude, then
  descend to up = 0. ArduPilot's RTL_ALT climb and loiter are not modelled.
- NAV_LAND (21): descend to up = 0 where the vehicle is, or, if it gives a latitude/
  longitude, fly there at the current altitude first. Its altitude is ignored.
- RTL and LAND end the mission: later items are reported as ignored.
- DO_JUMP (177) is followed with its repeat count (:mod:`uav_energy.missions.jumps`;
  "repeat forever" refused, the expansion capped).
- DO_CHANGE_SPEED (178) is reported as ignored: the six-stage model has no commanded
  speed (a leg accelerates at full thrust over part of its length and brakes over the
  rest, so its speed follows from its length and the rotor speed).
- Other non-navigation commands (DO_*, CONDITION_*) are ignored and reported. Other
  navigation commands (loiter unlimited, splines, VTOL, delay ...) raise
  :class:`MissionError`.

Positional items must use a global frame: relative altitude (GLOBAL_RELATIVE_ALT,
3 or 6) or AMSL (GLOBAL, 0 or 5: up = z - the origin's AMSL altitude); terrain frames
(GLOBAL_TERRAIN_ALT, 10 or 11) are refused: an altitude above the terrain needs a terrain
model, which neither the planner, the monitor nor the simulator has. NaN/inf
coordinates, latitudes outside [-90, 90], longitudes outside [-180, 180], altitudes more
than 100 km above or below home and negative or non-finite hold times raise
:class:`MissionError` naming the item.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from uav_energy.errors import MissionError
from uav_energy.missions.command_names import COMMAND_NAMES, command_name, is_nav_command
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
from uav_energy.missions.jumps import MAX_EXPANDED_ITEMS, expand_jumps
from uav_energy.missions.waypoint import MAX_ALTITUDE_M, MAX_HOLD_S, Waypoint

__all__ = [
    "CIRCLE_RATE_RAD_S",
    "LOITER_SPEED_M_S",
    "MAX_EXPANDED_ITEMS",
    "GeoItem",
    "IgnoredItem",
    "Route",
    "loiter_turns_time_s",
    "read_route",
    "start_position_m",
]

MAV_CMD_NAV_LOITER_TURNS = 18
MAV_CMD_DO_CHANGE_SPEED = 178
MAV_FRAME_GLOBAL_TERRAIN_ALT = 10
MAV_FRAME_GLOBAL_TERRAIN_ALT_INT = 11

LOITER_SPEED_M_S = 5.0
"""The speed round a NAV_LOITER_TURNS circle: PX4's default multicopter cruise speed
(MPC_XY_CRUISE, 5 m/s); ArduCopter's circle is also limited by its position controller's
speed. The six-stage model has no cruise speed of its own to take."""
CIRCLE_RATE_RAD_S = math.radians(20.0)
"""ArduCopter's circle turns at most CIRCLE_RATE, 20 deg/s by default (AC_Circle): on a
circle of less than 14.3 m radius that, not the speed, sets the time (18 s a turn)."""

SUPPORTED_NAV = (
    MAV_CMD_NAV_WAYPOINT,
    MAV_CMD_NAV_LOITER_TIME,
    MAV_CMD_NAV_LOITER_TURNS,
    MAV_CMD_NAV_TAKEOFF,
    MAV_CMD_NAV_RETURN_TO_LAUNCH,
    MAV_CMD_NAV_LAND,
)
_RELATIVE_FRAMES = (MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
_AMSL_FRAMES = (MAV_FRAME_GLOBAL, MAV_FRAME_GLOBAL_INT)
_TERRAIN_FRAMES = {
    MAV_FRAME_GLOBAL_TERRAIN_ALT: "GLOBAL_TERRAIN_ALT",
    MAV_FRAME_GLOBAL_TERRAIN_ALT_INT: "GLOBAL_TERRAIN_ALT_INT",
}
_POSITIONAL = (
    MAV_CMD_NAV_WAYPOINT,
    MAV_CMD_NAV_LOITER_TIME,
    MAV_CMD_NAV_LOITER_TURNS,
    MAV_CMD_NAV_TAKEOFF,
)
"""The items whose position or altitude the vehicle flies to (LAND's altitude is ignored)."""


def loiter_turns_time_s(turns: float, radius_m: float) -> float:
    """The time of ``turns`` turns of a NAV_LOITER_TURNS circle of ``radius_m`` (its sign is
    the direction): the length 2 pi |r| a turn at :data:`LOITER_SPEED_M_S`, or at the circle
    rate (:data:`CIRCLE_RATE_RAD_S`, ArduCopter) where that is slower; a radius of 0 turns
    in place at the circle rate."""
    r = abs(radius_m)
    speed_m_s = min(LOITER_SPEED_M_S, r * CIRCLE_RATE_RAD_S)
    per_turn_s = 2.0 * math.pi / CIRCLE_RATE_RAD_S if r == 0.0 else 2.0 * math.pi * r / speed_m_s
    return turns * per_turn_s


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
    param2: float = 0.0
    param3: float = 0.0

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
            param2=float(m.param2),
            param3=float(m.param3),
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
    notes: tuple[str, ...] = ()
    """How items were read where it is not plain (jumps followed, loiter turns as hover)."""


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
        self.notes: list[str] = []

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
        self.check_frame(it)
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

    def check_frame(self, it: GeoItem) -> None:
        if it.frame in _TERRAIN_FRAMES:
            raise self.fail(
                it,
                f"terrain frame {it.frame} ({_TERRAIN_FRAMES[it.frame]}): an altitude above the terrain "
                "needs a terrain model, which this project does not have; use relative "
                "altitude (frame 3) or AMSL (frame 0)",
                "frame",
            )

    def loiter_turns(self, it: GeoItem) -> float:
        turns, radius = it.param1, it.param3
        if not (math.isfinite(turns) and turns >= 0.0):
            raise self.fail(it, f"turns must be a finite number >= 0, got {turns!r}", "param1")
        if not math.isfinite(radius):
            raise self.fail(it, f"radius must be a finite number of m, got {radius!r}", "param3")
        hold_s = loiter_turns_time_s(turns, radius)
        if hold_s > MAX_HOLD_S:
            raise self.fail(
                it, f"{turns:g} turns take {hold_s:.3g} s, more than {MAX_HOLD_S:g} s", "param1"
            )
        self.notes.append(
            f"item {it.seq} ({command_name(it.command)}): {turns:g} turns of radius "
            f"{abs(radius):g} m, {hold_s:.1f} s at the radius, priced as a hover at the centre "
            "(the model has no circle flight)"
        )
        return hold_s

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
        if cmd in (MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_LOITER_TIME, MAV_CMD_NAV_LOITER_TURNS):
            hold_s = self.loiter_turns(it) if cmd == MAV_CMD_NAV_LOITER_TURNS else self.hold(it)
            up = self.altitude(it)
            en = self.horizontal(it) or self.pos[:2]
            self.go(it, (en[0], en[1], up), hold_s)
        elif cmd == MAV_CMD_NAV_TAKEOFF:
            target = (self.pos[0], self.pos[1], self.altitude(it))
            if target == self.pos:
                self.ignored.append(
                    IgnoredItem(it.seq, cmd, "takeoff to the current altitude: nothing to climb")
                )
            self.go(it, target, skip_still=True)
        elif cmd == MAV_CMD_NAV_RETURN_TO_LAUNCH:
            self.go(it, (0.0, 0.0, self.pos[2]), skip_still=True)
            self.go(it, (0.0, 0.0, 0.0), skip_still=True)
            return "NAV_RETURN_TO_LAUNCH"
        elif cmd == MAV_CMD_NAV_LAND:
            self.check_frame(it)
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
                "the six-stage model has no commanded speed: a leg accelerates at full thrust "
                "over part of its length and brakes over the rest, so its speed follows from "
                "its length and the rotor speed"
                if cmd == MAV_CMD_DO_CHANGE_SPEED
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
    flown, jump_notes = expand_jumps(items[1:] if home_skipped else items, reader.fail)
    ended_by: str | None = None
    for it in flown:
        if ended_by is not None:
            reader.ignored.append(
                IgnoredItem(it.seq, it.command, f"after {ended_by}, which ends the mission")
            )
            continue
        ended_by = reader.read(it)
    if not reader.waypoints:
        raise MissionError(
            source,
            "no waypoint to fly (a mission needs a NAV_WAYPOINT, LOITER_TIME, LOITER_TURNS, "
            "TAKEOFF, LAND or RTL that moves the vehicle)",
        )
    return Route(
        tuple(reader.waypoints),
        tuple(dict.fromkeys(reader.ignored)),  # a repeated item is listed once
        home_skipped,
        tuple(dict.fromkeys([*jump_notes, *reader.notes])),
    )


def start_position_m(
    items: Sequence[GeoItem], *, origin: GeoOrigin, source: str, home: bool | None = None
) -> Vector3 | None:
    """Where a mission file's vehicle starts: on the ground at home if its first positional
    item (waypoint, loiter, takeoff) is a NAV_TAKEOFF, else hovering above home at that
    item's altitude; None without one."""
    items = list(items)
    if items and (is_home_item(items[0]) if home is None else home):
        items = items[1:]
    for it in items:
        if it.command == MAV_CMD_NAV_TAKEOFF:
            _Reader(origin, (0.0, 0.0, 0.0), source).altitude(it)  # its errors first
            return (0.0, 0.0, 0.0)
        if it.command in _POSITIONAL:
            return (0.0, 0.0, _Reader(origin, (0.0, 0.0, 0.0), source).altitude(it))
    return None
