"""Geodesy at mission scale: a local tangent plane at the home position, and ENU <-> NED.

The paper's frame is local, in metres: x = East, y = North, z = Up (ENU), relative to
the origin (home). Mission files and MAVLink carry WGS84 latitude/longitude and an
altitude above home. :class:`GeoOrigin` converts between the two with a local tangent
plane on the WGS84 ellipsoid, scaled by the two principal radii of curvature at the
origin's latitude phi0::

    M = a (1 - e^2) / (1 - e^2 sin^2 phi0)^(3/2)   meridian radius (north-south)
    N = a / (1 - e^2 sin^2 phi0)^(1/2)             prime-vertical radius (east-west)
    north = M (phi - phi0)
    east  = N cos((phi0 + phi) / 2) (lambda - lambda0)
    up    = altitude above home (passed through)

The east scale is taken at the mid-latitude of the origin and the point (as ArduPilot's
``Location::get_distance_NED`` does), which removes the first-order error of a plane
scaled at phi0 alone (3 cm at 1 km at 45 deg) at no cost: latitude comes from ``north``
alone, so ``to_global`` is still the exact inverse. A round trip returns the same metres
to 1e-9 m (near longitude +/-180 deg the spacing of doubles in degrees, 2.8e-14 deg =
3 nm, is the limit).

Error, against the WGS84 geodesic (Vincenty) from the origin, worst direction, at a
45 deg origin: 0.8 mm at 1 km, 2 cm at 5 km, 8 cm at 10 km (it grows as the square of
the distance). Distances between two points of a mission are off by up to about
tan(phi0) dn / 2M relative, dn being their offset north of the origin (8e-5 at 1 km at
45 deg): the parallels' scale changes with latitude. Missions here span a few km.
Earth curvature (a drop of d^2 / 2R = 7.8 cm at 1 km) is not modelled: ``up`` is the
altitude above home as the vehicle flies it, ArduPilot's flat-earth convention too.

MAVLink's LOCAL_POSITION_NED uses x = North, y = East, z = Down; :func:`enu_to_ned`
and :func:`ned_to_enu` convert a vector (positions, velocities, forces) between them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from uav_energy.errors import MissionError

WGS84_SEMI_MAJOR_AXIS_M = 6378137.0
WGS84_FLATTENING = 1.0 / 298.257223563
WGS84_ECCENTRICITY_SQUARED = WGS84_FLATTENING * (2.0 - WGS84_FLATTENING)

MAX_ORIGIN_LATITUDE_DEG = 89.0
"""The tangent plane's east scale N cos(phi0) vanishes at the poles."""

Vector3 = tuple[float, float, float]


def _finite_in(source: str, key: str, value: float, low: float, high: float, why: str = "") -> None:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise MissionError(source, f"must be a number, got {type(value).__name__}", key=key)
    if not (math.isfinite(value) and low <= value <= high):
        raise MissionError(
            source, f"must be finite and in [{low:g}, {high:g}]{why}, got {value!r}", key=key
        )


@dataclass(frozen=True)
class GeoOrigin:
    """Home: WGS84 latitude/longitude in degrees and the altitude above mean sea level.

    The local ENU frame has its origin here (up = 0 at ``alt_amsl_m``).
    """

    lat_deg: float
    lon_deg: float
    alt_amsl_m: float = 0.0

    def __post_init__(self) -> None:
        m = MAX_ORIGIN_LATITUDE_DEG
        _finite_in(
            "origin", "lat_deg", self.lat_deg, -m, m, " (the tangent plane fails at the poles)"
        )
        _finite_in("origin", "lon_deg", self.lon_deg, -180.0, 180.0)
        _finite_in("origin", "alt_amsl_m", self.alt_amsl_m, -1.0e4, 1.0e5)
        for name in ("lat_deg", "lon_deg", "alt_amsl_m"):
            object.__setattr__(self, name, float(getattr(self, name)))

    @property
    def meridian_radius_m(self) -> float:
        """M: radius of curvature in the north-south direction at the origin's latitude."""
        s = math.sin(math.radians(self.lat_deg))
        w2 = 1.0 - WGS84_ECCENTRICITY_SQUARED * s * s
        return WGS84_SEMI_MAJOR_AXIS_M * (1.0 - WGS84_ECCENTRICITY_SQUARED) / (w2 * math.sqrt(w2))

    @property
    def prime_vertical_radius_m(self) -> float:
        """N: radius of curvature in the east-west direction at the origin's latitude."""
        s = math.sin(math.radians(self.lat_deg))
        return WGS84_SEMI_MAJOR_AXIS_M / math.sqrt(1.0 - WGS84_ECCENTRICITY_SQUARED * s * s)

    @property
    def _north_m_per_deg(self) -> float:
        return math.radians(self.meridian_radius_m)

    def _east_m_per_deg(self, lat_deg: float) -> float:
        """East metres per degree of longitude between the origin and latitude ``lat_deg``."""
        mid = math.radians(0.5 * (self.lat_deg + lat_deg))
        return math.radians(self.prime_vertical_radius_m) * math.cos(mid)

    def to_local(self, lat_deg: float, lon_deg: float, alt_rel_m: float) -> Vector3:
        """(east_m, north_m, up_m) of a point given by latitude, longitude and altitude above home."""
        d_lon = lon_deg - self.lon_deg
        if d_lon > 180.0:  # across the antimeridian (no rounding when it is not)
            d_lon -= 360.0
        elif d_lon < -180.0:
            d_lon += 360.0
        east = d_lon * self._east_m_per_deg(lat_deg)
        north = (lat_deg - self.lat_deg) * self._north_m_per_deg
        return (east, north, float(alt_rel_m))

    def to_global(self, east_m: float, north_m: float, up_m: float) -> Vector3:
        """(lat_deg, lon_deg, alt_rel_m) of a local ENU point; longitude wrapped to [-180, 180]."""
        lat = self.lat_deg + north_m / self._north_m_per_deg
        lon = self.lon_deg + east_m / self._east_m_per_deg(lat)
        if lon > 180.0:
            lon -= 360.0
        elif lon < -180.0:
            lon += 360.0
        return (lat, lon, float(up_m))


def enu_to_ned(v: tuple[float, float, float]) -> Vector3:
    """(east, north, up) -> (north, east, down), as MAVLink LOCAL_POSITION_NED orders it."""
    e, n, u = v
    return (float(n), float(e), -float(u))


def ned_to_enu(v: tuple[float, float, float]) -> Vector3:
    """(north, east, down) -> (east, north, up), the paper's frame."""
    n, e, d = v
    return (float(e), float(n), -float(d))
