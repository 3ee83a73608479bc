"""The reserve (issue 18, "the vehicle from the log"): the user's, else the vehicle's own
low-battery threshold from its parameters, else 10% of a pack; where it came from is said."""

from __future__ import annotations

import pytest

from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.estimator.reserve import Reserve
from uav_energy.samples import ParamSample

DRAWABLE = 72000.0


def test_without_a_threshold_the_reserve_is_a_tenth_of_a_pack():
    r = Reserve(None)
    assert r.reserve_as(0.8, DRAWABLE / 0.8) == pytest.approx(7200.0)
    assert "the log sets no low-battery threshold" in r.origin(0.8, DRAWABLE / 0.8)


def test_px4s_low_threshold_is_a_fraction_of_the_pack():
    r = Reserve(None)
    assert r.observe_param("BAT_LOW_THR", 0.15)
    assert not r.observe_param("BAT_CRIT_THR", 0.07)  # reported, not the reserve
    assert r.reserve_as(0.8, DRAWABLE / 0.8) == pytest.approx(0.15 * DRAWABLE)
    assert r.origin(0.8, DRAWABLE / 0.8).startswith("BAT_LOW_THR = 0.15")


def test_ardupilots_low_mah_is_an_absolute_reserve_and_zero_disables_it():
    r = Reserve(None)
    r.observe_param("BATT_LOW_MAH", 0.0)
    r.observe_param("BATT_LOW_VOLT", 13.3)
    assert r.reserve_as(0.8, DRAWABLE / 0.8) == pytest.approx(7200.0)
    assert "BATT_LOW_VOLT = 13.3 V" in r.origin(0.8, DRAWABLE / 0.8) and "voltage" in r.origin(
        0.8, DRAWABLE / 0.8
    )
    assert r.observe_param("BATT_LOW_MAH", 3000.0)
    assert r.reserve_as(0.8, DRAWABLE / 0.8) == pytest.approx(3000 * 3.6)
    assert r.reserve_as(0.5, 10000.0) == pytest.approx(500.0)  # the whole pack is no reserve


def test_the_users_reserve_wins_over_the_vehicles():
    r = Reserve(0.25)
    assert not r.observe_param("BAT_LOW_THR", 0.15)
    assert r.reserve_as(0.8, DRAWABLE / 0.8) == pytest.approx(0.25 * DRAWABLE)
    assert "yours" in r.origin(0.8, DRAWABLE / 0.8)


def test_the_monitor_keeps_the_vehicles_reserve():
    mon = EnergyMonitor(MonitorConfig(pack_count=1))
    before = mon.reserve_as
    mon.update(ParamSample(1_800_000_000 * 10**9, 1, "BAT_LOW_THR", 0.2))
    assert mon.reserve_as == pytest.approx(2.0 * before)


@pytest.mark.parametrize("value", [1.5, 1.0, 0.0, -0.2, float("nan")])
def test_a_low_fraction_that_is_no_fraction_is_not_used_and_the_summary_says_why(value):
    r = Reserve(None)
    r.observe_param("BAT_LOW_THR", value)
    assert r.reserve_as(0.8, DRAWABLE / 0.8) == pytest.approx(0.1 * DRAWABLE)
    assert f"BAT_LOW_THR = {value:g} is no fraction in (0, 1)" in r.origin(0.8, DRAWABLE / 0.8)


@pytest.mark.parametrize("mah", [20000.0, 30000.0, -5.0, float("nan")])
def test_a_low_mah_that_is_no_reserve_of_the_pack_is_not_used(mah):
    r = Reserve(None)
    r.observe_param("BATT_LOW_MAH", mah)
    assert r.reserve_as(0.8, DRAWABLE / 0.8) == pytest.approx(0.1 * DRAWABLE)  # 20000 mAh
    assert "is no reserve of a pack of 20000 mAh" in r.origin(0.8, DRAWABLE / 0.8)
