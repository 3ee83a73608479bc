"""A mission reconstructed from PX4's position setpoints (PX4 logs no mission topic before
v1.10): each new setpoint becomes a MISSION_ITEM_INT."""

from __future__ import annotations

import math

from uav_energy.errors import InputError
from uav_energy.importers.ulog_file import Topic
from uav_energy.mavlink.units import clamp_int, deg_e7
from uav_energy.missions.geo import GeoOrigin
from uav_energy.missions.items import (
    MAV_CMD_NAV_LAND,
    MAV_CMD_NAV_TAKEOFF,
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL_INT,
    MissionItem,
)

NAN = math.nan
SAME_SETPOINT_M = 1.0
_SETPOINT_COMMAND = {3: MAV_CMD_NAV_TAKEOFF, 4: MAV_CMD_NAV_LAND}  # else NAV_WAYPOINT


def reconstruct_mission(sp: Topic) -> list[MissionItem]:
    """MISSION_ITEM_INT items (seq from 1) of the distinct ``current`` setpoints of
    ``position_setpoint_triplet``: valid ones, consecutive ones within 1 m horizontally
    merged (the last kept: its altitude and type win, e.g. a landing after the return)."""
    groups: list[int] = []
    prev: tuple[float, float] | None = None
    for i in range(len(sp)):
        if not sp.col("current.valid")[i]:
            continue
        lat, lon = float(sp.col("current.lat")[i]), float(sp.col("current.lon")[i])
        if not (math.isfinite(lat) and math.isfinite(lon) and -90 < lat < 90):
            continue
        if prev is not None and _distance_m(prev, (lat, lon)) < SAME_SETPOINT_M:
            groups[-1] = i
        else:
            groups.append(i)
        prev = (lat, lon)
    items = []
    for seq, i in enumerate(groups, start=1):
        yaw = float(sp.col("current.yaw")[i])
        setpoint_type = clamp_int(sp.col("current.type")[i], 0, 255, unknown=0)
        items.append(
            MissionItem(
                seq=seq,
                command=_SETPOINT_COMMAND.get(setpoint_type, MAV_CMD_NAV_WAYPOINT),
                frame=MAV_FRAME_GLOBAL_INT,
                param2=float(sp.col("current.acceptance_radius")[i]),
                param4=math.degrees(yaw) if math.isfinite(yaw) else NAN,
                x=deg_e7(sp.col("current.lat")[i]),
                y=deg_e7(sp.col("current.lon")[i]),
                z=float(sp.col("current.alt")[i]),
            )
        )
    return items


def _distance_m(a: tuple[float, float], b: tuple[float, float]) -> float:
    try:
        east, north, _ = GeoOrigin(a[0], a[1]).to_local(b[0], b[1], 0.0)
    except InputError:
        return math.inf
    return math.hypot(east, north)
