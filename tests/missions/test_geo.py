"""Geodesy: the local tangent plane is exactly invertible and close to the WGS84 geodesic."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uav_energy.errors import MissionError
from uav_energy.missions.geo import GeoOrigin, enu_to_ned, ned_to_enu

OTTAWA = GeoOrigin(45.3876, -75.6960, 70.0)

WGS84_A = 6378137.0
WGS84_F = 1.0 / 298.257223563
WGS84_B = WGS84_A * (1.0 - WGS84_F)


def geodesic_distance_m(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """Vincenty's inverse formula on the WGS84 ellipsoid, written here from the formulas,
    independently of the module under test (0.1 mm accurate at these distances)."""
    f = WGS84_F
    big_l = math.radians(lon2 - lon1)
    u1 = math.atan((1 - f) * math.tan(math.radians(lat1)))
    u2 = math.atan((1 - f) * math.tan(math.radians(lat2)))
    su1, cu1, su2, cu2 = math.sin(u1), math.cos(u1), math.sin(u2), math.cos(u2)
    lam = big_l
    for _ in range(200):
        sl, cl = math.sin(lam), math.cos(lam)
        ss = math.hypot(cu2 * sl, cu1 * su2 - su1 * cu2 * cl)
        if ss == 0.0:
            return 0.0
        cs = su1 * su2 + cu1 * cu2 * cl
        sigma = math.atan2(ss, cs)
        sa = cu1 * cu2 * sl / ss
        c2a = 1 - sa * sa
        c2sm = cs - 2 * su1 * su2 / c2a if c2a else 0.0
        c = f / 16 * c2a * (4 + f * (4 - 3 * c2a))
        prev = lam
        lam = big_l + (1 - c) * f * sa * (sigma + c * ss * (c2sm + c * cs * (-1 + 2 * c2sm**2)))
        if abs(lam - prev) < 1e-13:
            break
    u2sq = c2a * (WGS84_A**2 - WGS84_B**2) / WGS84_B**2
    a_k = 1 + u2sq / 16384 * (4096 + u2sq * (-768 + u2sq * (320 - 175 * u2sq)))
    b_k = u2sq / 1024 * (256 + u2sq * (-128 + u2sq * (74 - 47 * u2sq)))
    ds = (
        b_k
        * ss
        * (
            c2sm
            + b_k
            / 4
            * (cs * (-1 + 2 * c2sm**2) - b_k / 6 * c2sm * (-3 + 4 * ss**2) * (-3 + 4 * c2sm**2))
        )
    )
    return WGS84_B * a_k * (sigma - ds)


def test_the_reference_agrees_with_a_textbook_value():
    # Flinders Peak -> Buninyong, Vincenty (1975): 54972.271 m
    d = geodesic_distance_m(
        -(37 + 57 / 60 + 3.72030 / 3600),
        144 + 25 / 60 + 29.52440 / 3600,
        -(37 + 39 / 60 + 10.15610 / 3600),
        143 + 55 / 60 + 35.38390 / 3600,
    )
    assert d == pytest.approx(54972.271, abs=1e-3)


@pytest.mark.parametrize(
    "east_north", [(160.0, 80.0), (0.0, 0.0), (-3000.0, 4500.0), (1e-6, -1e-6)]
)
def test_round_trip_is_exact(east_north):
    e, n = east_north
    lat, lon, alt = OTTAWA.to_global(e, n, 100.0)
    e2, n2, u2 = OTTAWA.to_local(lat, lon, alt)
    assert abs(e2 - e) < 1e-9 and abs(n2 - n) < 1e-9 and u2 == 100.0


@pytest.mark.parametrize("bearing_deg", range(0, 360, 15))
def test_one_km_is_within_half_a_metre_of_the_geodesic(bearing_deg):
    b = math.radians(bearing_deg)
    lat, lon, _ = OTTAWA.to_global(1000.0 * math.sin(b), 1000.0 * math.cos(b), 0.0)
    d = geodesic_distance_m(OTTAWA.lat_deg, OTTAWA.lon_deg, lat, lon)
    assert abs(d - 1000.0) < 0.5
    assert abs(d - 1000.0) < 1e-3  # the docstring's 0.8 mm


@pytest.mark.parametrize(("distance_m", "bound_m"), [(5000.0, 0.025), (10000.0, 0.1)])
def test_stated_error_at_a_few_km(distance_m, bound_m):
    worst = 0.0
    for k in range(0, 360, 10):
        b = math.radians(k)
        lat, lon, _ = OTTAWA.to_global(distance_m * math.sin(b), distance_m * math.cos(b), 0.0)
        worst = max(
            worst, abs(geodesic_distance_m(OTTAWA.lat_deg, OTTAWA.lon_deg, lat, lon) - distance_m)
        )
    assert worst < bound_m


def test_axes_are_east_north_up():
    lat, lon, alt = OTTAWA.to_global(100.0, 0.0, 5.0)
    assert lon > OTTAWA.lon_deg and lat == OTTAWA.lat_deg and alt == 5.0
    lat, lon, _ = OTTAWA.to_global(0.0, 100.0, 0.0)
    assert lat > OTTAWA.lat_deg and lon == OTTAWA.lon_deg


def test_antimeridian_wraps():
    o = GeoOrigin(10.0, 179.999, 0.0)
    lat, lon, _ = o.to_global(5000.0, 0.0, 0.0)
    assert -180.0 <= lon < -179.9
    e, n, _ = o.to_local(lat, lon, 0.0)
    assert e == pytest.approx(5000.0, abs=5e-9) and n == pytest.approx(0.0, abs=1e-9)


origins = st.builds(
    GeoOrigin,
    st.floats(-85.0, 85.0),
    st.floats(-120.0, 120.0),
    st.floats(-100.0, 5000.0),
)
offsets = st.tuples(
    st.floats(-5000.0, 5000.0), st.floats(-5000.0, 5000.0), st.floats(-100.0, 1000.0)
)


@settings(max_examples=300, deadline=None)
@given(origins, offsets)
def test_property_local_global_local_is_exact(origin, enu):
    back = origin.to_local(*origin.to_global(*enu))
    assert all(abs(a - b) < 1e-9 for a, b in zip(back, enu, strict=True))


@settings(max_examples=200, deadline=None)
@given(
    st.builds(GeoOrigin, st.floats(-85.0, 85.0), st.floats(-180.0, 180.0)),
    offsets,
)
def test_property_round_trip_anywhere_within_the_spacing_of_doubles(origin, enu):
    # near longitude +/-180 a double in degrees is 2.8e-14 deg = 3 nm apart
    back = origin.to_local(*origin.to_global(*enu))
    assert all(abs(a - b) < 5e-9 for a, b in zip(back, enu, strict=True))


@settings(max_examples=200, deadline=None)
@given(origins, st.floats(-0.04, 0.04), st.floats(-0.04, 0.04))
def test_property_global_local_global_is_exact(origin, d_lat, d_lon):
    lat, lon = origin.lat_deg + d_lat, origin.lon_deg + d_lon
    lat2, lon2, _ = origin.to_global(*origin.to_local(lat, lon, 0.0))
    assert abs(lat2 - lat) < 1e-12 and abs(lon2 - lon) < 1e-12


def test_ned_is_north_east_down():
    assert enu_to_ned((1.0, 2.0, 3.0)) == (2.0, 1.0, -3.0)
    assert ned_to_enu((2.0, 1.0, -3.0)) == (1.0, 2.0, 3.0)
    v = (-5.0, 3.0, -12.74)
    assert ned_to_enu(enu_to_ned(v)) == v


@pytest.mark.parametrize(
    ("args", "key"),
    [
        ((95.0, 0.0), "lat_deg"),
        ((89.5, 0.0), "lat_deg"),
        ((0.0, 181.0), "lon_deg"),
        ((math.nan, 0.0), "lat_deg"),
        ((0.0, 0.0, math.inf), "alt_amsl_m"),
        (("45", 0.0), "lat_deg"),
    ],
)
def test_bad_origin_is_a_mission_error_naming_the_key(args, key):
    with pytest.raises(MissionError, match=f"key '{key}'"):
        GeoOrigin(*args)
