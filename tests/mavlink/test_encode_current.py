"""Battery currents out: a charging (negative) current is sent as it is, not as "not
measured" (-1 cA, which the old SYS_STATUS clamp made of every charging current)."""

from __future__ import annotations

import math

import pytest

from uav_energy.mavlink import encode
from uav_energy.mavlink.decode import Decoder


@pytest.mark.parametrize("current_a", [-12.5, -0.5, 0.0, 0.004, 45.2])
def test_sys_status_and_battery_status_carry_charging_currents(current_a):
    d = Decoder()
    for msg in (
        encode.sys_status(voltage_v=16.2, current_a=current_a, remaining_pct=50),
        encode.battery_status(
            battery_id=0,
            cell_voltages_v=[4.0] * 4,
            current_a=current_a,
            consumed_mah=1000,
            consumed_energy_j=0,
            remaining_pct=50,
        ),
    ):
        (sample,) = d.decode(msg, 1_800_000_000 * 10**9)
        assert sample.current_a == pytest.approx(current_a, abs=0.005)


def test_an_unknown_current_is_minus_one_and_a_tiny_one_is_not_taken_for_it():
    assert encode.current_ca(None) == -1 and encode.current_ca(math.nan) == -1
    assert encode.current_ca(-0.01) == 0
    assert encode.current_ca(-1e9) == -encode.INT16_MAX
