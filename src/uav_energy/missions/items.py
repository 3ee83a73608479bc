"""Mission items as MAVLink carries them (MISSION_ITEM_INT), as plain frozen records.

This is the exchange type between mission files, the mission protocol and the flight
engine; it imports nothing of pymavlink (the adapter converts at the edge).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

# MAV_CMD values the project understands (common.xml).
MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_LOITER_UNLIM = 17
MAV_CMD_NAV_LOITER_TIME = 19
MAV_CMD_NAV_RETURN_TO_LAUNCH = 20
MAV_CMD_NAV_LAND = 21
MAV_CMD_NAV_TAKEOFF = 22
MAV_CMD_DO_JUMP = 177

# MAV_FRAME values.
MAV_FRAME_GLOBAL = 0
MAV_FRAME_LOCAL_NED = 1
MAV_FRAME_MISSION = 2
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3
MAV_FRAME_GLOBAL_INT = 5
MAV_FRAME_GLOBAL_RELATIVE_ALT_INT = 6

MAV_MISSION_TYPE_MISSION = 0


@dataclass(frozen=True)
class MissionItem:
    """One MISSION_ITEM_INT: x, y are latitude/longitude in degE7 for global frames
    (metres x1e4 for local frames, as the MAVLink spec says), z is altitude in metres."""

    seq: int
    command: int
    frame: int = MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: int = 0
    y: int = 0
    z: float = 0.0
    current: int = 0
    autocontinue: int = 1
    mission_type: int = MAV_MISSION_TYPE_MISSION


_GLOBAL_FRAMES = (
    MAV_FRAME_GLOBAL,
    MAV_FRAME_GLOBAL_INT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
)


def _int_coordinate(value: float, frame: int) -> int:
    if not math.isfinite(value):
        return 0
    return round(value * (1.0e7 if frame in _GLOBAL_FRAMES else 1.0))


def mission_item_from_floats(
    seq: int, command: int, frame: int, params: Sequence[float], autocontinue: bool
) -> MissionItem:
    """A file's item (params 1..7 as floats, latitude/longitude in degrees, NaN = unset) as
    MISSION_ITEM_INT for an upload: x, y in degE7 for global frames (0 for NaN); ``current``
    on seq 1."""
    p = list(params)
    return MissionItem(
        seq=seq,
        command=command,
        frame=frame,
        param1=p[0],
        param2=p[1],
        param3=p[2],
        param4=p[3],
        x=_int_coordinate(p[4], frame),
        y=_int_coordinate(p[5], frame),
        z=p[6],
        current=1 if seq == 1 else 0,
        autocontinue=1 if autocontinue else 0,
    )
