"""A mission as plain data: where the vehicle starts, the waypoints it flies, and the
environment the physics needs (external force, communication load, DLC source).

Positions are ENU metres relative to the origin (x = East, y = North, z = Up), the
paper's frame; :class:`~uav_energy.missions.geo.GeoOrigin` ties it to WGS84. Speeds are
not part of a mission: the six-stage model decides them (at ``rotor_speed_rad_s``).

:meth:`Mission.to_items` and :meth:`Mission.from_items` convert to and from MAVLink
mission items (:mod:`uav_energy.missions.commands` interprets the commands).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

from uav_energy.errors import MissionError
from uav_energy.missions.commands import GeoItem, IgnoredItem, read_route
from uav_energy.missions.geo import GeoOrigin, Vector3
from uav_energy.missions.items import (
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL_INT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    MissionItem,
)
from uav_energy.missions.waypoint import (
    MAX_POWER_W,
    MAX_ROTOR_SPEED_RAD_S,
    Waypoint,
    force,
    number,
    position,
)

__all__ = ["DEG_E7", "ItemImport", "Mission", "Waypoint", "import_geo_items", "import_items"]

DEG_E7 = 1.0e7
"""MISSION_ITEM_INT carries latitude/longitude in degrees x 1e7."""


@dataclass(frozen=True)
class Mission:
    """Everything the flight engine needs to fly a mission and the model to price it.

    - ``start_m``: where the vehicle starts, already airborne and hovering (ENU, m).
    - ``wind_force_n``: the wind's force on the vehicle (ENU, N); gravity is added by
      the physics. ``external_force_n``: if set, F_e used verbatim, gravity included,
      as the paper states it (Section V: [-5, 3, -12.74] N); exclusive with a non-zero
      wind.
    - ``comm_power_w``: default P_U while hovering at a waypoint;
      ``travel_comm_power_w``: P_U while travelling.
    - ``dlc_source_m``: the laser-charging source (ENU, m), None = no DLC;
      ``dlc_source_power_w``: its power, None = the eq. DLC2 bound (the physics decides).
    - ``rotor_speed_rad_s``: rotor speed of the six-stage legs, None = v_max.
    """

    name: str
    origin: GeoOrigin
    start_m: Vector3
    waypoints: tuple[Waypoint, ...]
    wind_force_n: Vector3 = (0.0, 0.0, 0.0)
    external_force_n: Vector3 | None = None
    comm_power_w: float = 0.0
    travel_comm_power_w: float = 0.0
    dlc_source_m: Vector3 | None = None
    dlc_source_power_w: float | None = None
    rotor_speed_rad_s: float | None = None

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        """Check (and normalise to floats and tuples) every field; raise :class:`MissionError`.

        Keys are named as in the TOML format (``waypoint[2].hold_s``); the source is the
        mission's name, which loaders replace with the file's.
        """
        src = f"mission '{self.name}'"
        if not isinstance(self.name, str) or not self.name.strip():
            raise MissionError(
                "mission", f"must be a non-empty string, got {self.name!r}", key="name"
            )
        if not isinstance(self.origin, GeoOrigin):
            raise MissionError(src, f"must be a GeoOrigin, got {self.origin!r}", key="origin")
        set_ = object.__setattr__
        set_(self, "start_m", position(src, "start_m", self.start_m))
        set_(self, "wind_force_n", force(src, "wind_force_n", self.wind_force_n))
        if self.external_force_n is not None:
            set_(self, "external_force_n", force(src, "external_force_n", self.external_force_n))
            if any(f != 0.0 for f in self.wind_force_n):
                raise MissionError(
                    src,
                    "give either external_force_n (F_e, gravity included) or wind_force_n, not both",
                    key="external_force_n",
                )
        for key in ("comm_power_w", "travel_comm_power_w"):
            set_(self, key, number(src, key, getattr(self, key), minimum=0.0, maximum=MAX_POWER_W))
        if self.dlc_source_m is not None:
            set_(self, "dlc_source_m", position(src, "dlc.source_m", self.dlc_source_m))
        if self.dlc_source_power_w is not None:
            if self.dlc_source_m is None:
                raise MissionError(
                    src,
                    "a DLC source power needs a source position (dlc.source_m)",
                    key="dlc.source_power_w",
                )
            p = number(
                src, "dlc.source_power_w", self.dlc_source_power_w, minimum=0.0, maximum=MAX_POWER_W
            )
            set_(self, "dlc_source_power_w", p)
        if self.rotor_speed_rad_s is not None:
            v = number(
                src, "rotor_speed_rad_s", self.rotor_speed_rad_s, maximum=MAX_ROTOR_SPEED_RAD_S
            )
            if v <= 0.0:
                raise MissionError(src, f"must be > 0, got {v!r}", key="rotor_speed_rad_s")
            set_(self, "rotor_speed_rad_s", v)
        if isinstance(self.waypoints, Waypoint) or not isinstance(self.waypoints, Sequence):
            raise MissionError(src, "must be a sequence of Waypoint", key="waypoint")
        set_(self, "waypoints", tuple(self.waypoints))
        if not self.waypoints:
            raise MissionError(src, "a mission needs at least one waypoint", key="waypoint")
        for i, wp in enumerate(self.waypoints):
            if not isinstance(wp, Waypoint):
                raise MissionError(src, f"must be a Waypoint, got {wp!r}", key=f"waypoint[{i}]")

    def to_items(self) -> list[MissionItem]:
        """The mission as MAVLink mission items, ArduPilot's convention.

        Item 0 is home. ArduPilot keeps the home position in mission slot 0: a download
        returns the current home there (MAV_CMD_NAV_WAYPOINT, absolute altitude frame,
        altitude AMSL) and an upload's item 0 is accepted but not used (home comes from
        arming or DO_SET_HOME); the mission runs from item 1. MAVProxy's ``wp`` module
        (pymavlink ``mavwp``) and Mission Planner write home the same way, and treat
        item 0 of a loaded list as home. So item 0 here is NAV_WAYPOINT at the origin in
        MAV_FRAME_GLOBAL_INT (5) with z = the origin's altitude AMSL (z = 0 in an AMSL
        frame would put home at sea level; ArduPilot ignores it either way). PX4 does
        not reserve item 0: drop it before uploading to PX4.

        Then one MAV_CMD_NAV_WAYPOINT per waypoint, seq 1.., in
        MAV_FRAME_GLOBAL_RELATIVE_ALT_INT (6): param1 = hold time in s, x/y = latitude/
        longitude in degE7 (rounded: 1e-7 deg is 1.1 cm), z = altitude above home;
        ``current`` = 1 on the first waypoint. Frames 5 and 6 are superseded (2024-03)
        by their synonyms 0 and 3, which ArduPilot sends on download; both are accepted
        by ArduPilot, PX4 and :meth:`from_items`. ArduCopter stores a waypoint's hold
        time in whole seconds. Comm powers, forces and DLC have no MAVLink item.
        """
        o = self.origin
        items = [
            MissionItem(
                seq=0,
                command=MAV_CMD_NAV_WAYPOINT,
                frame=MAV_FRAME_GLOBAL_INT,
                x=round(o.lat_deg * DEG_E7),
                y=round(o.lon_deg * DEG_E7),
                z=o.alt_amsl_m,
            )
        ]
        for seq, wp in enumerate(self.waypoints, start=1):
            lat, lon, alt = o.to_global(*wp.position_m)
            items.append(
                MissionItem(
                    seq=seq,
                    command=MAV_CMD_NAV_WAYPOINT,
                    frame=MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                    param1=wp.hold_s,
                    x=round(lat * DEG_E7),
                    y=round(lon * DEG_E7),
                    z=alt,
                    current=1 if seq == 1 else 0,
                )
            )
        return items

    @classmethod
    def from_items(
        cls,
        items: Sequence[MissionItem],
        *,
        template: Mission,
        start_m: Vector3 | None = None,
        home: bool | None = None,
    ) -> Mission:
        """A mission from MAVLink items (e.g. after an upload from a ground station).

        Name, origin, start, forces, communication and DLC come from ``template``
        (``start_m`` overrides its start); the waypoints from the items, read as
        :mod:`uav_energy.missions.commands` says (TAKEOFF, LAND, RTL, home in item 0 ...).
        ``home``: whether item 0 is home (None: decide). :func:`import_items` does the
        same and also reports the items it ignored.
        """
        return import_items(items, template=template, start_m=start_m, home=home).mission


@dataclass(frozen=True)
class ItemImport:
    """A mission read from items, and the items that did not change the flight."""

    mission: Mission
    ignored: tuple[IgnoredItem, ...]
    home_skipped: bool
    notes: tuple[str, ...] = ()
    """How items were read where it is not plain (jumps followed, loiter turns as hover)."""

    @property
    def ignored_count(self) -> int:
        return len(self.ignored)


def import_geo_items(
    items: Sequence[GeoItem],
    *,
    template: Mission,
    source: str,
    start_m: Vector3 | None = None,
    home: bool | None = None,
) -> ItemImport:
    """:meth:`Mission.from_items` for float-degree items (.plan files), with what was ignored."""
    start = template.start_m if start_m is None else position(source, "start_m", start_m)
    route = read_route(items, origin=template.origin, start_m=start, source=source, home=home)
    try:
        mission = replace(template, start_m=start, waypoints=route.waypoints)
    except MissionError as err:
        raise err.with_source(source) from None
    return ItemImport(mission, route.ignored, route.home_skipped, route.notes)


def import_items(
    items: Sequence[MissionItem],
    *,
    template: Mission,
    source: str = "mission items",
    start_m: Vector3 | None = None,
    home: bool | None = None,
) -> ItemImport:
    """A mission from MAVLink items, with the items it ignored (DO_*, after LAND ...)."""
    geo = [GeoItem.from_mission_item(m) for m in items]
    return import_geo_items(geo, template=template, source=source, start_m=start_m, home=home)
