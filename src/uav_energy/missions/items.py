"""Mission items as MAVLink carries them (MISSION_ITEM_INT), as plain frozen records.

This is the exchange type between mission files, the mission protocol and the flight
engine; it imports nothing of pymavlink (the adapter converts at the edge).
"""

from __future__ import annotations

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
