"""Distributed laser charging: units of alpha, the P_s bound, the corrected E_harv."""

import numpy as np
import pytest

from uav_energy.errors import InfeasibleError
from uav_energy.model import dlc
from uav_energy.model.params import PHANTOM2_E300

D = PHANTOM2_E300.dlc
P_CH = PHANTOM2_E300.battery.max_charge_power_w


def test_attenuation_is_0_951_per_km_and_not_the_km_bug():
    assert dlc.attenuation_per_m(D) * 1000 == pytest.approx(0.951, abs=5e-4)
    nu = float(dlc.transmission_efficiency(D, 100.0))
    assert nu == pytest.approx(np.exp(-0.0951), rel=1e-3)  # not ~1e-41


def test_source_bound_gives_exactly_the_charge_power():
    nu = float(dlc.transmission_efficiency(D, 250.0))
    bound = float(dlc.max_source_power_w(D, nu, P_CH))
    assert float(dlc.harvested_power_unclipped_w(D, bound, nu)) == pytest.approx(P_CH, rel=1e-12)
    assert float(dlc.harvested_power_w(D, 2 * bound, nu, P_CH)) == P_CH


def test_below_the_threshold_nothing_is_harvested():
    nu = 0.9
    thr = float(dlc.min_source_power_w(D, nu))
    assert thr > 0
    assert float(dlc.harvested_power_w(D, 0.5 * thr, nu, P_CH)) == 0.0
    assert float(dlc.harvested_power_w(D, 2.0 * thr, nu, P_CH)) > 0.0


def test_largest_distance_inverts_the_efficiency():
    d = dlc.max_distance_for_power_m(D, 50.0, 400.0)
    nu = float(dlc.transmission_efficiency(D, d))
    assert float(dlc.harvested_power_unclipped_w(D, 400.0, nu)) == pytest.approx(50.0, rel=1e-9)
    assert dlc.max_distance_for_power_m(D, 200.0, 100.0) == 0.0


def test_printed_harvested_energy_has_one_nu_too_many():
    nu, ps, dt = 0.8, 300.0, 20.0
    corrected = float(dlc.harvested_energy_j(D, ps, nu, dt, 1e9))
    printed = float(dlc.harvested_energy_j(D, ps, nu, dt, 1e9, variant="as_printed"))
    first = D.a1 * D.a2 * nu * ps * dt
    assert corrected - printed == pytest.approx(first * (1 - nu), rel=1e-12)


def test_integral_along_a_path_equals_the_constant_case():
    t = np.linspace(0, 20, 101)
    e = dlc.harvested_energy_along_j(D, 300.0, np.full_like(t, 120.0), t, P_CH)
    nu = float(dlc.transmission_efficiency(D, 120.0))
    assert e == pytest.approx(float(dlc.harvested_energy_j(D, 300.0, nu, 20.0, P_CH)), rel=1e-12)


def test_negative_distance_is_an_error():
    with pytest.raises(InfeasibleError):
        dlc.transmission_efficiency(D, -1.0)
