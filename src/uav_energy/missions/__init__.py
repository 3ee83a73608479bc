"""Missions as data: where the vehicle starts, the waypoints it flies, and the environment.

Pure data: nothing here imports pymavlink (a test checks). Positions are ENU metres from
the origin (x = East, y = North, z = Up), the paper's frame.

- :mod:`.geo`: :class:`GeoOrigin` (WGS84 <-> local tangent plane), ENU <-> NED.
- :mod:`.waypoint`, :mod:`.mission`: the records, their validation, MAVLink items.
- :mod:`.commands`: what MAVLink mission commands mean for the flight; :mod:`.jumps`:
  DO_JUMP followed; :mod:`.command_names`: the commands by name.
- :mod:`.toml_file`, :mod:`.plan`, :mod:`.waypoints_file`: the project's TOML format, QGC
  .plan files and Mission Planner .waypoints files.
- :mod:`.builtin`: the built-in missions and :func:`load_mission`.
- :mod:`.items`: MISSION_ITEM_INT as a frozen record.
"""

from uav_energy.missions.builtin import builtin_mission, builtin_names, load_mission
from uav_energy.missions.commands import GeoItem, IgnoredItem
from uav_energy.missions.geo import GeoOrigin, enu_to_ned, ned_to_enu
from uav_energy.missions.items import MissionItem
from uav_energy.missions.mission import ItemImport, Mission, import_items
from uav_energy.missions.plan import PlanFile, dumps_plan, load_plan, loads_plan
from uav_energy.missions.toml_file import dumps_mission, load_toml, loads_toml
from uav_energy.missions.waypoint import Waypoint

__all__ = [
    "GeoItem",
    "GeoOrigin",
    "IgnoredItem",
    "ItemImport",
    "Mission",
    "MissionItem",
    "PlanFile",
    "Waypoint",
    "builtin_mission",
    "builtin_names",
    "dumps_mission",
    "dumps_plan",
    "enu_to_ned",
    "import_items",
    "load_mission",
    "load_plan",
    "load_toml",
    "loads_plan",
    "loads_toml",
    "ned_to_enu",
]
