"""`uav-energy fleet`: the table per vehicle from a flights table in the row contract
(written here with pyarrow, no simulation), JSON, the figures through the output guard,
error rows counted and listed, every n/a with its reason, and bad input refused in one
line with exit code 2."""

from __future__ import annotations

import json
import sys
from datetime import UTC, datetime, timedelta

import pytest

from tests.cli_guard import run_cli
from tests.fleet.contract import SCHEMA, error_row, write_table

T0 = datetime(2027, 1, 15, 8, 0, tzinfo=UTC)


def _row(vehicle: str, k: int, *, hover_w: float = 900.0, days: float = 1.0, **over):
    row = dict.fromkeys(SCHEMA.names)
    row.update(
        source=f"/logs/{vehicle}_{k:02d}.bin",
        status="ok",
        vehicle_id=vehicle,
        start_time=T0 + timedelta(days=days * k),
        hover_time_s=60.0,
        hover_energy_j=hover_w * 60.0,
        hover_power_w=hover_w,
        internal_resistance_ohm=0.020 + 0.001 * k,
        internal_resistance_std_ohm=0.0002,
        capacity_as=36000.0 - 100.0 * k,
        capacity_std_as=50.0,
    )
    row.update(over)
    return row


@pytest.fixture
def table(tmp_path):
    rows = [_row("sysA", k, hover_w=1000.0 if k == 3 else 900.0) for k in range(6)]
    rows += [_row("sysB", k, days=2.0) for k in range(4)]
    rows.insert(2, error_row("/logs/bad.ulg", "bad.ulg: byte 12: not a ULog"))
    return write_table(rows, tmp_path / "flights.parquet")


def _one_line(r, code: int = 2) -> str:
    assert r.code == code, r.stderr
    assert len(r.error_lines) == 1 and "Traceback" not in r.stderr, r.stderr
    return r.error_lines[0]


def test_the_table_lists_each_vehicles_flights_trends_outliers_and_error_rows(table):
    r = run_cli(["fleet", str(table)], inputs=[table])
    assert r.code == 0, r.stderr
    out = r.stdout
    assert "11 rows, 10 flights used, 1 error rows, 2 vehicles" in out
    assert "vehicle sysA: 6 flights" in out and "vehicle sysB: 4 flights" in out
    assert "internal resistance trend  1.0000 +- " in out  # 1 mOhm per flight, as written
    assert "outlier  flight 3 " in out and "/logs/sysA_03.bin" in out
    assert "/logs/bad.ulg: bad.ulg: byte 12: not a ULog" in out
    # sysB has 4 flights: too few to judge outliers, and it says so
    assert "not judged: 4 flights with a figure (needs >= 5)" in out


def test_json_carries_the_trends_per_flight_and_per_day_and_the_outliers(table):
    r = run_cli(["fleet", str(table), "--json"], inputs=[table])
    assert r.code == 0, r.stderr
    out = json.loads(r.stdout)
    assert [e["source"] for e in out["error_rows"]] == ["/logs/bad.ulg"]
    a, b = out["vehicles"]
    assert a["vehicle_id"] == "sysA" and a["outliers"] == [3]
    assert a["internal_resistance_ohm_per_flight"]["slope"] == pytest.approx(0.001, rel=1e-9)
    assert a["capacity_as_per_day"]["slope"] == pytest.approx(-100.0, rel=1e-9)
    assert b["capacity_as_per_day"]["slope"] == pytest.approx(-50.0, rel=1e-9)  # 2 days apart
    hover = a["hover_energy_per_min_j_per_flight"]  # the outlier left out: flat at 54 kJ/min
    assert hover["flights"] == 5 and hover["slope"] == pytest.approx(0.0, abs=1e-9)
    f3 = a["flights"][3]
    assert f3["hover_energy_per_min_j"] == pytest.approx(60_000.0)
    assert "hover power 1000 W" in f3["outlier"]


def test_flights_are_ordered_by_their_start_time_not_by_their_row(tmp_path):
    rows = [_row("v", k) for k in (4, 0, 3, 1, 2)]
    table = write_table(rows, tmp_path / "t.parquet")
    out = json.loads(run_cli(["fleet", str(table), "--json"], inputs=[table]).stdout)
    [v] = out["vehicles"]
    assert [f["source"] for f in v["flights"]] == [f"/logs/v_{k:02d}.bin" for k in range(5)]


def test_every_na_says_why(tmp_path):
    rows = [
        _row(
            "v",
            k,
            capacity_as=None,
            capacity_std_as=None,
            capacity_note="not identifiable: the remaining % steps 2 times (needs >= 5)",
        )
        for k in range(3)
    ]
    rows.append(_row("v", 3, hover_time_s=None, hover_energy_j=None, hover_power_w=None))
    table = write_table(rows, tmp_path / "t.parquet")
    r = run_cli(["fleet", str(table)], inputs=[table])
    assert r.code == 0, r.stderr
    assert "n/a  capacity_as: not identifiable: the remaining % steps 2 times" in r.stdout
    assert (
        "n/a  hover_energy_per_min_j: no hover time or energy: the row has no figure and "
        "says no reason" in r.stdout
    )
    assert (
        "capacity trend  n/a per flight, n/a per day (no trend: 1 flight with a figure" in r.stdout
    )


def test_plots_are_one_png_per_vehicle_through_the_guard(table, tmp_path):
    folder = tmp_path / "plots"
    r = run_cli(["fleet", str(table), "--plot", str(folder)], inputs=[table])
    assert r.code == 0, r.stderr
    pngs = sorted(p.name for p in folder.iterdir())
    assert pngs == ["vehicle_sysA.png", "vehicle_sysB.png"]
    assert all((folder / p).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs)


def test_a_plot_folder_that_is_a_file_is_refused_before_any_work(table):
    line = _one_line(run_cli(["fleet", str(table), "--plot", str(table)], inputs=[table]))
    assert "--plot" in line and "is a file, not a folder" in line


def test_a_file_that_is_not_parquet_is_one_line(tmp_path):
    bad = tmp_path / "flights.parquet"
    bad.write_bytes(b"not parquet at all")
    line = _one_line(run_cli(["fleet", str(bad)], inputs=[bad]))
    assert "not a readable Parquet file" in line and str(bad) in line


def test_a_parquet_without_the_contracts_columns_is_one_line(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    other = tmp_path / "other.parquet"
    pq.write_table(pa.table({"source": ["a"], "status": ["ok"]}), other)
    line = _one_line(run_cli(["fleet", str(other)], inputs=[other]))
    assert "not a flights table: the columns error, vehicle_id" in line


def test_a_missing_file_is_one_line(tmp_path):
    line = _one_line(run_cli(["fleet", str(tmp_path / "none.parquet")]))
    assert "no such file" in line


def test_a_table_of_error_rows_only_says_there_is_nothing_to_report(tmp_path):
    table = write_table([error_row("/logs/a.bin", "a.bin: empty")], tmp_path / "t.parquet")
    r = run_cli(["fleet", str(table)], inputs=[table])
    assert r.code == 1
    assert "no flight to report: all 1 rows are errors" in r.stderr
    assert "/logs/a.bin: a.bin: empty" in r.stdout  # still listed


def test_without_pyarrow_it_names_the_extra_to_install(table, monkeypatch):
    for name in [m for m in sys.modules if m == "pyarrow" or m.startswith("pyarrow.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "pyarrow", None)  # import pyarrow -> ImportError
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)
    line = _one_line(run_cli(["fleet", str(table)], inputs=[table]))
    assert "needs pyarrow" in line and "pip install 'uav-energy[fleet]'" in line


def test_a_vehicle_id_from_a_log_cannot_break_the_table_or_restyle_the_terminal(tmp_path):
    rows = [_row("evil\n\x1b[31mred", k) for k in range(3)]
    table = write_table(rows, tmp_path / "t.parquet")
    r = run_cli(["fleet", str(table)], inputs=[table])
    assert r.code == 0, r.stderr
    assert "\x1b" not in r.stdout and "vehicle evil\\n\\x1b[31mred: 3 flights" in r.stdout


def test_a_vehicle_without_pack_or_hover_figures_still_gets_its_figure(tmp_path):
    rows = [
        _row(
            "v",
            k,
            internal_resistance_ohm=None,
            capacity_as=None,
            hover_time_s=None,
            hover_energy_j=None,
            hover_power_w=None,
        )
        for k in range(2)
    ]
    table = write_table(rows, tmp_path / "t.parquet")
    folder = tmp_path / "plots"
    r = run_cli(["fleet", str(table), "--plot", str(folder)], inputs=[table])
    assert r.code == 0, r.stderr
    assert (folder / "vehicle_v.png").read_bytes()[:4] == b"\x89PNG"


def test_a_null_figures_reason_comes_from_the_rows_not_available(tmp_path):
    why = {
        "internal_resistance_ohm": "calibration: not identifiable: the current barely varies",
        "hover_time_s": "the log has no position",
    }
    rows = [
        _row(
            "v",
            k,
            internal_resistance_ohm=None,
            hover_time_s=None,
            hover_energy_j=None,
            not_available=json.dumps(why),
        )
        for k in range(3)
    ]
    table = write_table(rows, tmp_path / "t.parquet", extra={"not_available": "string"})
    out = json.loads(run_cli(["fleet", str(table), "--json"], inputs=[table]).stdout)
    na = out["vehicles"][0]["flights"][0]["not_available"]
    assert na["internal_resistance_ohm"] == why["internal_resistance_ohm"]
    assert na["hover_energy_per_min_j"] == "no hover time or energy: the log has no position"
