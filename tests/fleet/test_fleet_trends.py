"""Issue 20's acceptance for the fleet report: a generated fleet whose packs age across
flights (the internal resistance rising, the capacity falling, seeded) shows the trends it
was given, within their uncertainty, and flags the one flight drawn with a damaged motor
and no other.

The rows are made here as ``uav-energy batch`` makes them (the replay summary and the pack
health of each log, :mod:`tests.fleet.contract`), written to Parquet in the contract's
schema, and read back by the report."""

from __future__ import annotations

import itertools
import json

import pytest

from tests.fleet.contract import error_row, flight_row, write_table
from uav_energy.fleet.report import fleet_report
from uav_energy.sim.ageing_fleet import AgeingSpec, make_fleet

SPEC = AgeingSpec(vehicles=3, flights=8, duration_s=90.0, seed=20, outlier=(1, 5))
SIGMAS = 3.0


@pytest.fixture(scope="module")
def fleet(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fleet")
    truth = json.loads(make_fleet(SPEC, folder).read_text())
    rows = [flight_row(folder / f["file"]) for f in truth["flights"]]
    rows.append(error_row(str(folder / "broken.bin"), "broken.bin: not a log"))
    table = write_table(rows, folder / "flights.parquet")
    return truth, fleet_report(table)


def _vehicle(report, system_id):
    [v] = [v for v in report.vehicles if v.vehicle_id == f"sys{system_id}"]
    return v


def test_every_vehicle_is_reported_with_its_flights_in_time_order(fleet):
    truth, report = fleet
    assert len(report.vehicles) == SPEC.vehicles
    for given in truth["vehicles"]:
        v = _vehicle(report, given["system_id"])
        files = [f["file"] for f in truth["flights"] if f["system_id"] == given["system_id"]]
        assert [f.source.rsplit("/", 1)[-1] for f in v.flights] == files
        days = [f.days for f in v.flights]
        assert days[0] == 0.0 and all(b > a for a, b in itertools.pairwise(days))


def test_the_error_row_is_counted_and_listed_not_used(fleet):
    _, report = fleet
    assert [e.error for e in report.errors] == ["broken.bin: not a log"]
    assert report.rows == SPEC.vehicles * SPEC.flights + 1
    assert sum(len(v.flights) for v in report.vehicles) == SPEC.vehicles * SPEC.flights


@pytest.mark.parametrize("figure", ["r", "c"])
def test_the_fitted_slope_is_the_given_one_within_its_uncertainty(fleet, figure):
    """Against the slope of the values the flights were given (the vehicle's line plus
    the generator's per-flight scatter: what these flights show), within 3 sigma; the sign
    of the line itself."""
    truth, report = fleet
    key = "r_slope_ohm_per_flight" if figure == "r" else "c_slope_as_per_flight"
    for given in truth["vehicles"]:
        v = _vehicle(report, given["system_id"])
        trend = v.resistance_per_flight if figure == "r" else v.capacity_per_flight
        assert trend.flights == SPEC.flights
        assert trend.slope is not None and trend.slope_std is not None
        assert (trend.slope > 0) == (given[key] > 0)
        flown = given[f"flights_{key}"]
        assert abs(trend.slope - flown) <= SIGMAS * trend.slope_std, (trend, flown)
        # and the uncertainty is small enough to say something: the ageing is seen
        assert abs(trend.slope) > SIGMAS * trend.slope_std


def test_each_flights_pack_figures_are_the_ones_it_flew_with(fleet):
    truth, report = fleet
    for given in truth["flights"]:
        f = _vehicle(report, given["system_id"]).flights[given["flight"]]
        assert f.internal_resistance_ohm == pytest.approx(
            given["internal_resistance_ohm"], rel=0.01
        )
        assert f.capacity_as == pytest.approx(given["capacity_as"], rel=0.01)


def test_the_damaged_motors_flight_is_flagged_and_no_other(fleet):
    truth, report = fleet
    [bad] = [f for f in truth["flights"] if f["outlier"]]
    flagged = [(v.vehicle_id, f.number) for v in report.vehicles for f in v.flights if f.outlier]
    assert flagged == [(f"sys{bad['system_id']}", bad["flight"])]
    line = _vehicle(report, bad["system_id"]).flights[bad["flight"]]
    assert "hover power" in line.outlier and "energy per minute of hover" in line.outlier


def test_the_per_day_trend_is_the_per_flight_one_over_the_days_between_flights(fleet):
    _, report = fleet
    for v in report.vehicles:
        per_day, per_flight = v.resistance_per_day, v.resistance_per_flight
        assert per_day.slope is not None and per_flight.slope is not None
        mean_days = v.flights[-1].days / (len(v.flights) - 1)
        # flights are 0.5-2.5 days apart at random: the two agree to the spacing's scatter
        assert per_day.slope * mean_days == pytest.approx(per_flight.slope, rel=0.35)
