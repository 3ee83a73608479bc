"""Issue 20 end to end: an ageing fleet of simulated flights (sim.ageing_fleet), every log
through `uav-energy batch` on a local Dask cluster, then `uav-energy fleet` on its table:
each vehicle's internal resistance and capacity trends are the ones it was given, within
their uncertainty, and the damaged-motor flight is the outlier."""

from __future__ import annotations

import json

import pytest

from tests.cli_guard import run_cli
from uav_energy.sim.ageing_fleet import AgeingSpec, make_fleet

pytest.importorskip("distributed", reason="the fleet extra (pip install 'uav-energy[fleet]')")

SIGMAS = 3.0


@pytest.mark.slow  # 12 flights flown, then a local cluster replays them
def test_the_batch_table_gives_the_fleet_report_the_trends_the_fleet_was_given(tmp_path):
    truth = json.loads(
        make_fleet(
            AgeingSpec(vehicles=2, flights=6, duration_s=60.0, outlier=(1, 4)), tmp_path / "fleet"
        ).read_text()
    )
    out = tmp_path / "flights.parquet"
    r = run_cli(["batch", str(tmp_path / "fleet"), "--out", str(out), "--workers", "2", "--json"])
    assert r.code == 0, r.stderr
    outcome = json.loads(r.stdout)
    assert (outcome["done"], outcome["failed"], outcome["skipped"]) == (12, 0, {".json": 1})
    report = run_cli(["fleet", str(out), "--json"])
    assert report.code == 0, report.stderr
    vehicles = {v["vehicle_id"]: v for v in json.loads(report.stdout)["vehicles"]}
    for given in truth["vehicles"]:
        got = vehicles[f"sys{given['system_id']}"]
        for trend, key in (
            ("internal_resistance_ohm_per_flight", "flights_r_slope_ohm_per_flight"),
            ("capacity_as_per_flight", "flights_c_slope_as_per_flight"),
        ):
            fit = got[trend]
            assert abs(fit["slope"] - given[key]) <= SIGMAS * fit["slope_std"], (trend, fit, given)
    # the damaged motor: vehicle 1 (sys12), flight 4; nothing else
    assert (vehicles["sys12"]["outliers"], vehicles["sys11"]["outliers"]) == ([4], [])
