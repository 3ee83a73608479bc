"""Built-in missions, and :func:`load_mission`: a built-in name or a .plan, .waypoints or
.toml file.

Built-ins are TOML files in ``uav_energy/data/missions`` (read with importlib.resources):

- ``paper``: the experiment of Section V. w_I = [100, 50, 50] m -> w_D = [160, 80, 100] m
  against F_e = [-5, 3, -12.74] N (gravity included, as printed), hover 20 s with
  P_U = 5 W, DLC source on the ground below the destination, [160, 80, 0] m, at the
  eq. DLC2 bound. Origin: Carleton University, Ottawa.
- ``survey``: a lawnmower survey that ends by draining the pack: starting above home at
  40 m, 8 lanes of 500 m due north at 40 m, 100 m apart (x = 100 .. 800 m east), a
  waypoint every 100 m (48 waypoints), 5 s hold at each with P_U = 5 W, 1 W while
  travelling, a mild wind [1.5, -1.0, 0.0] N and a 300 W DLC source at home.
  ``survey.plan`` next to it is the same survey as a QGC plan.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from uav_energy.errors import MissionError
from uav_energy.missions.items import MissionItem
from uav_energy.missions.mission import Mission
from uav_energy.missions.plan import load_plan
from uav_energy.missions.toml_file import load_toml, loads_toml
from uav_energy.missions.waypoints_file import load_waypoints

_BUILTINS = ("paper", "survey")


def builtin_names() -> tuple[str, ...]:
    """The names :func:`load_mission` accepts besides file paths."""
    return _BUILTINS


def _choices() -> str:
    return f"built-in missions: {', '.join(_BUILTINS)}; or a .plan, .waypoints or .toml file"


def builtin_mission(name: str) -> Mission:
    """The built-in mission ``name`` (see the module docstring)."""
    if name not in _BUILTINS:
        raise MissionError(f"mission '{name}'", "unknown", hint=_choices())
    ref = resources.files("uav_energy") / "data" / "missions" / f"{name}.toml"
    text = ref.read_text(encoding="utf-8")
    return loads_toml(
        text, source=f"built-in mission '{name}' (uav_energy/data/missions/{name}.toml)"
    )


def load_mission(spec: str | Path) -> Mission:
    """A mission from a built-in name ("paper", "survey") or a path ending in .plan,
    .waypoints or .toml.

    An unknown name or a missing file raises :class:`MissionError` listing the built-ins.
    """
    return load_mission_with_notes(spec)[0]


def load_mission_with_notes(spec: str | Path) -> tuple[Mission, tuple[str, ...]]:
    """:func:`load_mission`, with one line for each thing the file holds that is not flown
    (ignored items, speeds, fences: a .plan's or a .waypoints file's notes)."""
    source = load_mission_source(spec)
    return source.mission, source.notes


@dataclass(frozen=True)
class MissionSource:
    """A mission as loaded: the mission, the notes, and the file's own mission items."""

    mission: Mission
    notes: tuple[str, ...]
    items: tuple[MissionItem, ...] | None
    """Home (item 0) and every item of a .plan or .waypoints file as MISSION_ITEM_INT, as
    a vehicle flying it would hold them; None for TOML and built-ins (no items of their
    own: ``mission.to_items()`` gives one per waypoint)."""


def load_mission_source(spec: str | Path) -> MissionSource:
    """:func:`load_mission_with_notes`, with the file's items."""
    path = Path(spec)
    suffix = path.suffix.lower()
    if isinstance(spec, str) and spec in _BUILTINS:
        return MissionSource(builtin_mission(spec), (), None)
    if suffix not in (".plan", ".toml", ".waypoints"):
        raise MissionError(
            f"mission '{spec}'",
            "not a built-in mission nor a .plan/.waypoints/.toml file",
            hint=_choices(),
        )
    if not path.is_file():
        raise MissionError(str(path), "no such file", hint=_choices())
    if suffix == ".plan":
        plan = load_plan(path)
        return MissionSource(plan.mission, plan.notes, plan.items)
    if suffix == ".waypoints":
        wp = load_waypoints(path)
        return MissionSource(wp.mission, wp.notes, wp.items)
    return MissionSource(load_toml(path), (), None)
