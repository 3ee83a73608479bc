"""A profile's open-circuit voltage curve: its checks (one-line errors naming the key), its
TOML round trip, the voltage model using it (the linear default without one), and reading
it backwards; and the placement from a voltage with its uncertainty."""

from __future__ import annotations

import math
from dataclasses import replace
from itertools import pairwise

import pytest
from hypothesis import given
from hypothesis import strategies as st

from uav_energy.errors import ParameterError
from uav_energy.estimator.pack_voltage import place_from_voltage
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.model.voltage import fill_from_open_circuit_v, open_circuit_voltage_v
from uav_energy.profile_file import dumps_profile, loads_profile

SOC = (0.0, 0.1, 0.5, 0.9, 1.0)
CELL_V = (3.3, 3.6, 3.8, 4.0, 4.2)
B = replace(PHANTOM2_E300.battery, ocv_soc=SOC, ocv_cell_v=CELL_V)
DRAWABLE_AS = B.splitting_factor * B.capacity_as


def _profile(soc: object, cell_v: object) -> str:
    return f"[battery]\nocv_soc = {soc!r}\nocv_cell_v = {cell_v!r}\n"


def _curve_ok(soc: list[float], cell_v: list[float]) -> bool:
    return (
        len(soc) == len(cell_v) >= 2
        and all(0.0 <= x <= 1.0 for x in soc)
        and all(b > a for a, b in pairwise(soc))
        and all(2.5 <= v <= 4.5 for v in cell_v)
        and all(b > a for a, b in pairwise(cell_v))
    )


numbers = st.floats(min_value=-1.0, max_value=6.0, allow_nan=False)


@given(st.lists(numbers, max_size=6), st.lists(numbers, max_size=6))
def test_a_curve_is_taken_exactly_when_it_is_valid_else_the_error_names_its_key(soc, cell_v):
    text = _profile(soc, cell_v)
    if not soc and not cell_v:
        assert loads_profile(text, source="p.toml").battery.ocv_soc == ()
    elif _curve_ok(soc, cell_v):
        b = loads_profile(text, source="p.toml").battery
        assert b.ocv_soc == tuple(soc) and b.ocv_cell_v == tuple(cell_v)
    else:
        with pytest.raises(ParameterError) as err:
            loads_profile(text, source="p.toml")
        message = str(err.value)
        assert "\n" not in message and "p.toml" in message
        assert "'battery.ocv_soc'" in message or "'battery.ocv_cell_v'" in message


def test_a_curve_that_is_not_a_list_of_numbers_is_refused_by_name():
    with pytest.raises(ParameterError, match=r"battery\.ocv_cell_v.*list of numbers"):
        loads_profile('[battery]\nocv_soc = [0, 1]\nocv_cell_v = "3.3,4.2"\n', source="p")
    with pytest.raises(ParameterError, match=r"battery\.ocv_soc.*must be a number"):
        loads_profile('[battery]\nocv_soc = [0, "1"]\nocv_cell_v = [3.3, 4.2]\n', source="p")


def test_a_profile_with_a_curve_reads_back_exactly_and_one_without_writes_none():
    v = replace(PHANTOM2_E300, battery=B)
    assert loads_profile(dumps_profile(v), source="round trip") == v
    assert "ocv" not in dumps_profile(PHANTOM2_E300)


@given(st.floats(min_value=0.0, max_value=1.0))
def test_without_a_curve_the_voltage_is_the_linear_default(fill):
    b = PHANTOM2_E300.battery
    full = b.splitting_factor * b.capacity_as
    assert open_circuit_voltage_v(b, fill * full) == pytest.approx(3 * (3.3 + 0.9 * fill))


@pytest.mark.parametrize(("fill", "cell_v"), [(0.0, 3.3), (0.3, 3.7), (0.95, 4.1), (1.0, 4.2)])
def test_with_a_curve_the_voltage_is_interpolated_between_its_points(fill, cell_v):
    assert open_circuit_voltage_v(B, fill * DRAWABLE_AS) == pytest.approx(3 * cell_v)


@given(st.floats(min_value=0.0, max_value=1.0))
def test_the_curve_read_backwards_gives_the_fill_it_was_read_at(fill):
    got, slope = fill_from_open_circuit_v(B, open_circuit_voltage_v(B, fill * DRAWABLE_AS))
    assert got == pytest.approx(fill, abs=1e-9)
    assert slope > 0


def test_a_resting_voltage_places_the_pack_with_the_curves_slope_as_its_uncertainty():
    flat = place_from_voltage(B, 0, 3 * 3.7, 0.05, disarmed=False)  # 0.1..0.5: 0.2 V a cell
    steep = place_from_voltage(B, 0, 3 * 3.45, 0.05, disarmed=False)  # 0..0.1: 0.3 V a cell
    assert flat.fill == pytest.approx(0.3) and steep.fill == pytest.approx(0.05)
    assert flat.sigma > steep.sigma > 0
    # 20 mV of noise (and 1 mV cells) over the pack's 3 x 0.2 V per 0.4 of fill
    assert flat.sigma == pytest.approx(0.02 * 0.4 / 0.6, rel=0.01)


def test_under_load_the_sag_is_added_back_only_when_the_profile_gives_r_int():
    loaded = place_from_voltage(B, 0, 3 * 3.7, 20.0, disarmed=False)
    assert loaded.fill is None and "no internal resistance" in loaded.why
    with_r = replace(B, internal_resistance_ohm=0.015)
    v = open_circuit_voltage_v(with_r, 0.3 * DRAWABLE_AS) - 20.0 * 0.015
    placed = place_from_voltage(with_r, 0, v, 20.0, disarmed=False)
    assert placed.fill == pytest.approx(0.3, abs=1e-9) and "sag" in placed.why
    assert placed.sigma > place_from_voltage(with_r, 0, v + 0.3, 0.0, disarmed=True).sigma
    assert place_from_voltage(B, 0, 3 * 3.7, 20.0, disarmed=True).fill == pytest.approx(0.3)


def test_without_a_curve_the_voltage_places_nothing_and_says_why():
    placed = place_from_voltage(PHANTOM2_E300.battery, 0, 11.1, 0.0, disarmed=True)
    assert placed.fill is None and "no open-circuit voltage curve" in placed.why
    assert not math.isnan(placed.sigma)


def test_a_voltage_placement_is_the_pack_filters_prior_that_a_later_remaining_refines():
    from uav_energy.estimator.pack_fit import PackFit

    fit = PackFit(PHANTOM2_E300.battery, 1)
    assert fit.place(0, 0.62, 0.05, 0.0)
    assert fit.placed_now and not fit.place(0, 0.3, 0.05, 0.0)  # once: later ones refine
    y1, sigma = fit.available_as(0) or (math.nan, math.nan)
    assert y1 == pytest.approx(0.62 * DRAWABLE_AS)
    # the fill's 5% and the drawable charge's 20% (the profile's prior) at 62% full
    assert sigma == pytest.approx(math.hypot(0.05, 0.62 * 0.2) * DRAWABLE_AS, rel=1e-6)
    fill_sigma = math.sqrt(fit.P[1, 1])  # the counter reads 0: a_0 is the fill
    assert fill_sigma == pytest.approx(0.05)
    assert fit.observe(0, 0.60, 0.0)  # the vehicle's remaining %, sure to 0.1%
    y1, _ = fit.available_as(0) or (math.nan, math.nan)
    assert y1 == pytest.approx(0.60 * DRAWABLE_AS, rel=0.01)
    assert math.sqrt(fit.P[1, 1]) < 0.05 * fill_sigma
    assert fit.observe(0, 0.10, 0.0)  # far off: placed again by the report
    assert fit.resets == 1
    assert (fit.available_as(0) or (math.nan,))[0] == pytest.approx(0.10 * DRAWABLE_AS)
