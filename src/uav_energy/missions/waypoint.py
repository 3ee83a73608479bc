"""One waypoint, and the validators every mission reader shares.

A waypoint is a place in the paper's frame (ENU metres from the origin, z up) and what
the vehicle does on arrival: hover ``hold_s`` seconds drawing ``comm_power_w`` for
communication.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from uav_energy.errors import MissionError
from uav_energy.missions.geo import Vector3


def number(
    source: str,
    key: str,
    value: Any,
    *,
    minimum: float | None = None,
    maximum: float | None = None,
) -> float:
    """``value`` as a finite float (>= ``minimum``, <= ``maximum`` if given), else
    :class:`MissionError`."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise MissionError(
            source, f"must be a number, got {type(value).__name__} {value!r}", key=key
        )
    v = float(value)
    if not math.isfinite(v):
        raise MissionError(source, f"must be a finite number, got {value!r}", key=key)
    if minimum is not None and v < minimum:
        raise MissionError(source, f"must be >= {minimum:g}, got {value!r}", key=key)
    if maximum is not None and v > maximum:
        raise MissionError(source, f"must be <= {maximum:g}, got {value!r}", key=key)
    return v


MAX_HOLD_S = 1.0e7
"""A hold time of at most about four months (the CLI's longest duration too)."""
MAX_POWER_W = 1.0e6
"""A communication or DLC source power of at most 1 MW: the model multiplies and divides
by powers, and 1e300 W overflows."""
MAX_ROTOR_SPEED_RAD_S = 1.0e6
"""The model takes rotor speeds to the fifth power: 1e6 rad/s (10 million rpm) is far
beyond any rotor and far from an overflow."""


def vector(source: str, key: str, value: Any) -> Vector3:
    """``value`` as three finite floats, else :class:`MissionError`."""
    if isinstance(value, str | bytes) or not isinstance(value, Sequence) or len(value) != 3:
        raise MissionError(
            source, f"must be a list of 3 numbers [east, north, up], got {value!r}", key=key
        )
    x, y, z = (number(source, key, v) for v in value)
    return (x, y, z)


MAX_HORIZONTAL_M = 2.5e7
"""East and north within 25,000 km of home: farther than any latitude/longitude can be
(the antipode is 20,000 km away), short of where the model's squares overflow."""
MAX_ALTITUDE_M = 1.0e5
"""Up within 100 km of home, above or below: the edge of space."""
MAX_FORCE_N = 1.0e6
"""Each component of a force within 1 MN: a thousand times what lifts a quadrotor."""


def altitude(source: str, key: str, value: Any) -> float:
    """``value`` as an altitude above home within +/- :data:`MAX_ALTITUDE_M`."""
    up = number(source, key, value)
    if abs(up) > MAX_ALTITUDE_M:
        raise MissionError(
            source,
            f"altitude must be within +/-{MAX_ALTITUDE_M:g} m of home, got {value!r}",
            key=key,
        )
    return up


def position(source: str, key: str, value: Any) -> Vector3:
    """``value`` as an ENU position (m from home) within the bounds above, else
    :class:`MissionError`: a coordinate of 1e300 would overflow the model's arithmetic."""
    east, north, up = vector(source, key, value)
    if abs(east) > MAX_HORIZONTAL_M or abs(north) > MAX_HORIZONTAL_M:
        raise MissionError(
            source,
            f"east and north must be within +/-{MAX_HORIZONTAL_M:g} m of home, got {value!r}",
            key=key,
        )
    if abs(up) > MAX_ALTITUDE_M:
        raise MissionError(
            source, f"up must be within +/-{MAX_ALTITUDE_M:g} m of home, got {value!r}", key=key
        )
    return (east, north, up)


def force(source: str, key: str, value: Any) -> Vector3:
    """``value`` as a force (N, ENU), each component within +/- :data:`MAX_FORCE_N`."""
    f = vector(source, key, value)
    if any(abs(c) > MAX_FORCE_N for c in f):
        raise MissionError(
            source, f"each component must be within +/-{MAX_FORCE_N:g} N, got {value!r}", key=key
        )
    return f


@dataclass(frozen=True)
class Waypoint:
    """One place to fly to and what to do there.

    ``position_m`` is ENU, relative to the origin, z up. ``hold_s``: hover time on
    arrival. ``comm_power_w``: P_U while hovering here (None = the mission's default).
    ``seq``: the MAVLink mission item it came from or becomes (-1 = none); provenance
    only, so it takes no part in equality.
    """

    position_m: Vector3
    hold_s: float = 0.0
    comm_power_w: float | None = None
    seq: int = field(default=-1, compare=False)

    def __post_init__(self) -> None:
        src = "waypoint"
        object.__setattr__(self, "position_m", position(src, "position_m", self.position_m))
        object.__setattr__(
            self, "hold_s", number(src, "hold_s", self.hold_s, minimum=0.0, maximum=MAX_HOLD_S)
        )
        if self.comm_power_w is not None:
            p = number(src, "comm_power_w", self.comm_power_w, minimum=0.0, maximum=MAX_POWER_W)
            object.__setattr__(self, "comm_power_w", p)
        if isinstance(self.seq, bool) or not isinstance(self.seq, int):
            raise MissionError(src, f"must be an integer, got {self.seq!r}", key="seq")
