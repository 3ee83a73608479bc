"""One flight's pack health: the internal resistance and the capacity a simulated pack
flew with come back within their stated uncertainty; where a log cannot identify them
they are None and the note says why (no battery report, a current that never varies, a
remaining % that is the vehicle's capacity parameter or a voltage estimate, too few
steps), never a made-up figure."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

from uav_energy.calibration.dataset import load_flight
from uav_energy.calibration.fit_pack import fit_internal_resistance
from uav_energy.estimator.config import MonitorConfig
from uav_energy.fleet.pack_health import estimate_pack_health, pack_health_of
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.sim.ageing_fleet import FlightTruth, fly

BATTERY = PHANTOM2_E300.battery
SIGMAS = 3.0


def _pack(r_ohm: float, capacity_as: float):
    battery = dataclasses.replace(BATTERY, internal_resistance_ohm=r_ohm, capacity_as=capacity_as)
    return dataclasses.replace(PHANTOM2_E300, battery=battery)


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    """Three simulated flights of 75 s: an ideal pack, a fresh one and a worn one."""
    folder = tmp_path_factory.mktemp("packs")
    out = {}
    for r, c in ((0.0, 36000.0), (0.012, 35000.0), (0.045, 30000.0)):
        path = folder / f"r{r:g}.mcap"
        truth = FlightTruth(0, 7, 0, path.name, 1.8e9, r, c, None)
        fly(truth, _pack(r, c), path, 75.0)
        out[r] = (path, c)
    return out


@pytest.mark.parametrize("r_ohm", [0.012, 0.045])
def test_the_pack_it_flew_with_comes_back_within_its_uncertainty(flown, r_ohm):
    path, capacity = flown[r_ohm]
    h = estimate_pack_health(path, MonitorConfig())
    assert h.internal_resistance_ohm is not None and h.internal_resistance_std_ohm is not None
    assert abs(h.internal_resistance_ohm - r_ohm) <= SIGMAS * h.internal_resistance_std_ohm
    assert h.capacity_as is not None and h.capacity_std_as is not None
    assert abs(h.capacity_as - capacity) <= SIGMAS * h.capacity_std_as
    assert h.capacity_std_as < 0.005 * capacity  # a 75 s flight pins it to < 0.5%
    assert "voltage sag" in h.notes[0] and "steps of the remaining %" in h.notes[1]


def test_taking_the_open_circuit_drift_out_makes_the_resistance_surer(flown):
    """The window means alone (calibrate's fit) leave the OCV's slide in the residual."""
    path, _ = flown[0.045]
    flight = load_flight(path)
    plain, _ = fit_internal_resistance([flight.battery], BATTERY)
    h = pack_health_of(flight, BATTERY)
    assert plain is not None and h.internal_resistance_std_ohm is not None
    assert h.internal_resistance_std_ohm < 0.2 * plain.estimates[0].std


def test_an_ideal_pack_has_no_resistance_to_find(flown):
    path, capacity = flown[0.0]
    h = estimate_pack_health(path, MonitorConfig())
    assert h.internal_resistance_ohm is None and h.internal_resistance_std_ohm is None
    assert h.notes[0].startswith("not identifiable")
    assert h.capacity_as == pytest.approx(capacity, rel=0.005)


def test_a_log_without_battery_reports_has_neither_figure(flown):
    flight = dataclasses.replace(load_flight(flown[0.012][0]), battery=None)
    h = pack_health_of(flight, BATTERY)
    assert (h.internal_resistance_ohm, h.capacity_as) == (None, None)
    assert all("no battery report" in n for n in h.notes)


def test_a_current_that_never_varies_leaves_the_resistance_unknown(flown):
    flight = load_flight(flown[0.012][0])
    b = flight.battery
    steady = dataclasses.replace(b, current_a=np.full(len(b), 90.0))
    h = pack_health_of(dataclasses.replace(flight, battery=steady), BATTERY)
    assert h.internal_resistance_ohm is None
    assert "barely varies" in h.notes[0]


def test_a_remaining_percent_counted_from_the_capacity_parameter_is_not_a_measurement(flown):
    path, capacity = flown[0.012]
    flight = load_flight(path)
    told = BATTERY.splitting_factor * capacity  # what the simulator's % counts down
    real = dataclasses.replace(
        flight, simulated=False, capacity_param_as=told, capacity_note="BATT_CAPACITY = 7778 mAh"
    )
    h = pack_health_of(real, BATTERY)
    assert h.capacity_as is None and h.capacity_std_as is None
    assert "capacity parameter" in h.notes[1] and "BATT_CAPACITY" in h.notes[1]


def test_a_remaining_percent_that_rises_on_a_drain_is_a_voltage_estimate(flown):
    flight = load_flight(flown[0.012][0])
    b = flight.battery
    fill = b.remaining_fraction.copy()
    fill[40] += 0.01  # one report 1% up while the counter went on counting
    h = pack_health_of(
        dataclasses.replace(flight, battery=dataclasses.replace(b, remaining_fraction=fill)),
        BATTERY,
    )
    assert h.capacity_as is None
    assert "estimates it from the voltage" in h.notes[1]


def test_too_few_steps_of_the_remaining_percent_give_no_capacity(flown):
    flight = load_flight(flown[0.012][0])
    short = flight.between(0.0, 8.0)
    h = pack_health_of(short, BATTERY)
    assert h.capacity_as is None
    steps = re.match(
        r"not identifiable: the remaining % steps (\d+) times? \(needs >= 5", h.notes[1]
    )
    assert steps is not None and int(steps.group(1)) < 5, h.notes[1]
