"""Missions as small TOML files (the project's own format; docs/missions.md).

Every value is SI with its unit in its name; positions are ENU metres from the origin
(x = East, y = North, z = Up). Top-level keys come before the tables::

    name = "paper-experiment"                 # required
    start_m = [100.0, 50.0, 50.0]             # required: airborne start, ENU m
    external_force_n = [-5.0, 3.0, -12.74]    # F_e verbatim, gravity included, or:
    # wind_force_n = [1.5, -1.0, 0.0]         # wind only (default 0); not both
    comm_power_w = 5.0                        # default P_U hovering at a waypoint (0)
    travel_comm_power_w = 0.0                 # P_U while travelling (0)
    # rotor_speed_rad_s = 1000.0              # six-stage legs; omit = v_max

    [origin]                                  # required: home, WGS84
    lat_deg = 45.3876
    lon_deg = -75.6960
    alt_amsl_m = 70.0

    [dlc]                                     # optional: laser-charging source
    source_m = [160.0, 80.0, 0.0]
    # source_power_w = 400.0                  # omit = at the eq. DLC2 bound

    [[waypoint]]                              # one or more, flown in order
    position_m = [160.0, 80.0, 100.0]         # or lat_deg, lon_deg, alt_m (above home)
    hold_s = 20.0                             # hover on arrival (0)
    comm_power_w = 5.0                        # omit = the mission's comm_power_w

An unknown key, a wrong type, a missing key, NaN or infinity, a negative hold time or
power, a value beyond the bounds of :mod:`.waypoint` (a position, a force, a hold time,
a power, a rotor speed) raise :class:`MissionError` naming the file and the key
(``waypoint[2].hold_s``, 0-based). :func:`dumps_mission` writes a file that
:func:`load_toml` reads back equal.
"""

from __future__ import annotations

import json
import re
import tomllib
from pathlib import Path
from typing import Any

from uav_energy.errors import MissionError
from uav_energy.missions.geo import GeoOrigin, Vector3
from uav_energy.missions.mission import Mission
from uav_energy.missions.waypoint import (
    MAX_HOLD_S,
    MAX_POWER_W,
    Waypoint,
    altitude,
    force,
    number,
    position,
)

_TOP_KEYS = (
    "name",
    "start_m",
    "wind_force_n",
    "external_force_n",
    "comm_power_w",
    "travel_comm_power_w",
    "rotor_speed_rad_s",
    "origin",
    "dlc",
    "waypoint",
)
_ORIGIN_KEYS = ("lat_deg", "lon_deg", "alt_amsl_m")
_DLC_KEYS = ("source_m", "source_power_w")
_WAYPOINT_KEYS = ("position_m", "lat_deg", "lon_deg", "alt_m", "hold_s", "comm_power_w")
_TOML_POSITION = re.compile(r"\s*\(at line (\d+), column (\d+)\)\s*$")


def _known(src: str, table: dict[str, Any], known: tuple[str, ...], prefix: str = "") -> None:
    for key in table:
        if key not in known:
            raise MissionError(
                src, f"unknown key (known: {', '.join(known)})", key=f"{prefix}{key}"
            )


def _table(src: str, data: dict[str, Any], key: str) -> dict[str, Any]:
    value = data[key]
    if not isinstance(value, dict):
        raise MissionError(src, f"must be a table [{key}], got {type(value).__name__}", key=key)
    return value


def _required(src: str, data: dict[str, Any], key: str, prefix: str = "") -> Any:
    if key not in data:
        raise MissionError(src, "missing (required)", key=f"{prefix}{key}")
    return data[key]


def _origin(src: str, data: dict[str, Any]) -> GeoOrigin:
    if "origin" not in data:
        raise MissionError(
            src,
            "missing (required): a table [origin] with lat_deg, lon_deg, alt_amsl_m",
            key="origin",
        )
    table = _table(src, data, "origin")
    _known(src, table, _ORIGIN_KEYS, "origin.")
    values = [_required(src, table, k, "origin.") for k in _ORIGIN_KEYS]
    try:
        return GeoOrigin(*values)
    except MissionError as err:
        raise MissionError(src, err.reason, key=f"origin.{err.key}") from None


def _waypoint(src: str, i: int, table: Any, origin: GeoOrigin) -> Waypoint:
    prefix = f"waypoint[{i}]"
    if not isinstance(table, dict):
        raise MissionError(src, "must be a table", key=prefix)
    _known(src, table, _WAYPOINT_KEYS, f"{prefix}.")
    geo = [k for k in ("lat_deg", "lon_deg", "alt_m") if k in table]
    if "position_m" in table and geo:
        raise MissionError(
            src,
            "give either position_m or lat_deg/lon_deg/alt_m, not both",
            key=f"{prefix}.{geo[0]}",
        )
    where: Vector3
    if "position_m" in table:
        where = position(src, f"{prefix}.position_m", table["position_m"])
    elif geo:
        lat, lon, alt = (
            number(src, f"{prefix}.{k}", _required(src, table, k, f"{prefix}."))
            for k in ("lat_deg", "lon_deg", "alt_m")
        )
        if not -90.0 <= lat <= 90.0:
            raise MissionError(src, f"must be in [-90, 90], got {lat!r}", key=f"{prefix}.lat_deg")
        if not -180.0 <= lon <= 180.0:
            raise MissionError(src, f"must be in [-180, 180], got {lon!r}", key=f"{prefix}.lon_deg")
        altitude(src, f"{prefix}.alt_m", alt)
        where = origin.to_local(lat, lon, alt)
    else:
        raise MissionError(
            src, "missing: position_m or lat_deg/lon_deg/alt_m", key=f"{prefix}.position_m"
        )
    hold = number(
        src, f"{prefix}.hold_s", table.get("hold_s", 0.0), minimum=0.0, maximum=MAX_HOLD_S
    )
    comm = table.get("comm_power_w")
    if comm is not None:
        comm = number(src, f"{prefix}.comm_power_w", comm, minimum=0.0, maximum=MAX_POWER_W)
    return Waypoint(where, hold, comm, seq=i + 1)


def mission_from_dict(data: dict[str, Any], *, source: str) -> Mission:
    """A mission from the TOML layout (as ``tomllib`` returns it)."""
    src = source
    _known(src, data, _TOP_KEYS)
    name = _required(src, data, "name")
    if not isinstance(name, str) or not name.strip():
        raise MissionError(src, f"must be a non-empty string, got {name!r}", key="name")
    origin = _origin(src, data)
    start = position(src, "start_m", _required(src, data, "start_m"))
    tables = _required(src, data, "waypoint")
    if not isinstance(tables, list):
        raise MissionError(src, "must be an array of tables: write [[waypoint]]", key="waypoint")
    if not tables:
        raise MissionError(src, "a mission needs at least one [[waypoint]]", key="waypoint")
    waypoints = tuple(_waypoint(src, i, t, origin) for i, t in enumerate(tables))
    kwargs: dict[str, Any] = {}
    for key in ("wind_force_n", "external_force_n"):
        if key in data:
            kwargs[key] = force(src, key, data[key])
    for key in ("comm_power_w", "travel_comm_power_w", "rotor_speed_rad_s"):
        if key in data:
            kwargs[key] = number(src, key, data[key])
    if "dlc" in data:
        dlc = _table(src, data, "dlc")
        _known(src, dlc, _DLC_KEYS, "dlc.")
        kwargs["dlc_source_m"] = position(
            src, "dlc.source_m", _required(src, dlc, "source_m", "dlc.")
        )
        if "source_power_w" in dlc:
            kwargs["dlc_source_power_w"] = number(src, "dlc.source_power_w", dlc["source_power_w"])
    try:
        return Mission(name, origin, start, waypoints, **kwargs)
    except MissionError as err:
        raise err.with_source(src) from None


def loads_toml(text: str, *, source: str = "<string>") -> Mission:
    """A mission from TOML text; ``source`` names it in errors."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        message = str(err)
        m = _TOML_POSITION.search(message)
        line = int(m.group(1)) if m else None
        if m:
            message = f"{message[: m.start()]} (column {m.group(2)})"
        raise MissionError(source, f"not valid TOML: {message}", line=line) from None
    except RecursionError:  # tomllib recurses once per level: thousands of [[[[ ...
        raise MissionError(
            source,
            "not a mission: its TOML is nested too deeply to read (a mission is a few levels deep)",
        ) from None
    return mission_from_dict(data, source=source)


def load_toml(path: str | Path) -> Mission:
    """A mission from a TOML file; errors name the file and the key."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as err:
        raise MissionError(str(p), f"cannot read file: {err.strerror}") from None
    return loads_toml(text, source=str(p))


def _string(s: str) -> str:
    return json.dumps(s, ensure_ascii=False).replace("\x7f", "\\u007f")


def _vec(v: Vector3) -> str:
    return "[" + ", ".join(repr(float(x)) for x in v) + "]"


def dumps_mission(mission: Mission) -> str:
    """The TOML text of ``mission``; :func:`loads_toml` reads it back equal."""
    m = mission
    lines = [f"name = {_string(m.name)}", f"start_m = {_vec(m.start_m)}"]
    if m.external_force_n is not None:
        lines.append(f"external_force_n = {_vec(m.external_force_n)}")
    else:
        lines.append(f"wind_force_n = {_vec(m.wind_force_n)}")
    lines.append(f"comm_power_w = {m.comm_power_w!r}")
    lines.append(f"travel_comm_power_w = {m.travel_comm_power_w!r}")
    if m.rotor_speed_rad_s is not None:
        lines.append(f"rotor_speed_rad_s = {m.rotor_speed_rad_s!r}")
    o = m.origin
    lines += ["", "[origin]", f"lat_deg = {o.lat_deg!r}", f"lon_deg = {o.lon_deg!r}"]
    lines.append(f"alt_amsl_m = {o.alt_amsl_m!r}")
    if m.dlc_source_m is not None:
        lines += ["", "[dlc]", f"source_m = {_vec(m.dlc_source_m)}"]
        if m.dlc_source_power_w is not None:
            lines.append(f"source_power_w = {m.dlc_source_power_w!r}")
    for wp in m.waypoints:
        lines += [
            "",
            "[[waypoint]]",
            f"position_m = {_vec(wp.position_m)}",
            f"hold_s = {wp.hold_s!r}",
        ]
        if wp.comm_power_w is not None:
            lines.append(f"comm_power_w = {wp.comm_power_w!r}")
    return "\n".join(lines) + "\n"
