"""MAVLink mission commands by name, and which of them are navigation commands."""

from __future__ import annotations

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


def command_name(command: int) -> str:
    """``MAV_CMD_<name> (<number>)`` where the name is known, else the number."""
    name = COMMAND_NAMES.get(command)
    return f"MAV_CMD_{name} ({command})" if name else f"command {command}"


def is_nav_command(command: int) -> bool:
    """True for navigation commands (they move the vehicle or hold it), as ArduPilot counts."""
    return 16 <= command <= MAV_CMD_NAV_LAST or command in _NAV_BEYOND_LAST
