"""A steady wind for planning: its speed and the direction it blows from, as the force it
puts on the vehicle through the drag model (:func:`uav_energy.model.hover.wind_force_from_speed_n`).

Directions are meteorological: the compass bearing the wind comes FROM, degrees clockwise
from north (a 270 deg wind blows from the west towards the east). The mission frame is ENU
(x = East, y = North), so a wind from bearing b blows along -(sin b, cos b, 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uav_energy.errors import InputError
from uav_energy.model import hover
from uav_energy.model.params import AirframeParams

MAX_WIND_M_S = 100.0
"""Above a category-5 hurricane; the drag force grows with the square of the speed."""


@dataclass(frozen=True)
class Wind:
    speed_m_s: float
    from_deg: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.speed_m_s) and 0.0 <= self.speed_m_s <= MAX_WIND_M_S):
            raise InputError(
                f"wind speed must be a finite number >= 0 and <= {MAX_WIND_M_S:g} m/s, "
                f"got {self.speed_m_s!r}"
            )
        if not math.isfinite(self.from_deg):
            raise InputError(f"wind direction must be a finite number, got {self.from_deg!r}")

    @property
    def velocity_m_s(self) -> tuple[float, float, float]:
        """The air's velocity (ENU, m/s): towards the bearing opposite ``from_deg``."""
        b = math.radians(self.from_deg)
        return (-self.speed_m_s * math.sin(b), -self.speed_m_s * math.cos(b), 0.0)

    def force_n(self, airframe: AirframeParams) -> tuple[float, float, float]:
        """The wind's drag force on the vehicle (ENU, N), 0.5 rho C_d A |u| u."""
        f = np.asarray(hover.wind_force_from_speed_n(airframe, self.velocity_m_s), dtype=float)
        return (float(f[0]), float(f[1]), float(f[2]))


def parse_wind(text: str) -> Wind:
    """``SPEED_M_S@FROM_DEG`` (e.g. ``6@270``) as a :class:`Wind`; InputError otherwise."""
    speed, sep, direction = text.partition("@")
    if not sep:
        raise InputError(
            f"wind must be SPEED_M_S@FROM_DEG (e.g. 6@270: 6 m/s from the west), got {text!r}"
        )
    try:
        s, d = float(speed), float(direction)
    except ValueError:
        raise InputError(
            f"wind must be SPEED_M_S@FROM_DEG with two numbers (e.g. 6@270), got {text!r}"
        ) from None
    return Wind(s, d % 360.0 if math.isfinite(d) else d)


def bearing_deg(east_m: float, north_m: float) -> float:
    """The compass bearing (deg clockwise from north) of a horizontal direction."""
    return math.degrees(math.atan2(east_m, north_m)) % 360.0
