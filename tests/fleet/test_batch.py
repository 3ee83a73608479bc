"""`uav-energy batch` in one process (``--workers 0``): what it reads, the rows it writes,
bad logs as error rows, and the one-line refusals."""

from __future__ import annotations

import json
import os
import shutil
import sys
from pathlib import Path

import pytest

from tests.cli_guard import run_cli
from tests.fleet.conftest import table
from uav_energy.fleet.schema import COLUMNS, arrow_schema


def _batch(*args: object, inputs=()):  # type: ignore[no-untyped-def]
    return run_cli(["batch", *map(str, args), "--workers", "0"], inputs=inputs)


def test_a_damaged_log_and_random_bytes_among_good_ones_become_error_rows_with_their_messages(
    tmp_path, flight_logs
):
    folder = tmp_path / "logs"
    folder.mkdir()
    good = [shutil.copy(p, folder / p.name) for p in flight_logs[:3]]
    data = flight_logs[3].read_bytes()
    damaged = folder / "cut.mcap"
    damaged.write_bytes(data[: len(data) // 3])  # a recording cut short
    noise = folder / "noise.ulg"
    noise.write_bytes(os.urandom(20_000))
    out = tmp_path / "t.parquet"
    r = _batch(folder, "--out", out, inputs=[*good, damaged, noise])
    assert r.code == 0, r.stderr
    rows = {os.path.basename(row["source"]): row for row in table(out)}
    assert sorted(rows) == sorted(["cut.mcap", "noise.ulg", *(os.path.basename(p) for p in good)])
    for name in map(os.path.basename, good):
        assert rows[name]["status"] == "ok" and rows[name]["error"] is None
    for name, says in (("cut.mcap", "byte "), ("noise.ulg", "noise.ulg")):
        row = rows[name]
        assert row["status"] == "error"
        assert says in row["error"] and "\n" not in row["error"]
        assert str(folder / name) in row["error"]  # the file the user has, not a temporary one
        assert row["consumed_model_as"] is None and row["duration_s"] is None  # no figure
    # the same messages in the outcome, and a one-line warning with the count
    warning = [ln for ln in r.stderr.splitlines() if ln.startswith("uav-energy: warning:")]
    assert len(warning) == 1 and warning[0].startswith("uav-energy: warning: 2 of 5 logs")
    assert rows["cut.mcap"]["error"] in r.stdout


def test_folders_are_searched_deep_non_logs_in_them_skipped_with_a_count_and_named_ones_kept(
    tmp_path, flight_logs
):
    deep = tmp_path / "fleet" / "vehicle-a" / "2026"
    deep.mkdir(parents=True)
    shutil.copy(flight_logs[0], deep / "a.mcap")
    (deep / "notes.md").write_text("not a log")
    (tmp_path / "fleet" / "params.csv").write_text("x")
    named = tmp_path / "readme.txt"
    named.write_text("a text file named on the command line")
    out = tmp_path / "t.parquet"
    r = run_cli(
        [
            "batch",
            str(tmp_path / "fleet"),
            str(named),
            "--out",
            str(out),
            "--workers",
            "0",
            "--json",
        ]
    )
    assert r.code == 0, r.stderr
    outcome = json.loads(r.stdout)
    assert outcome["skipped"] == {".md": 1, ".csv": 1}
    rows = table(out)
    assert [(os.path.basename(x["source"]), x["status"]) for x in rows] == [
        ("a.mcap", "ok"),
        ("readme.txt", "error"),
    ]
    assert "accepted formats" in rows[1]["error"]


def test_a_glob_takes_the_logs_it_matches(tmp_path, flight_logs):
    folder = tmp_path / "logs"
    folder.mkdir()
    for p in flight_logs[:2]:
        shutil.copy(p, folder / p.name)
    (folder / "other.md").write_text("x")
    out = tmp_path / "t.parquet"
    r = _batch(str(folder / "*"), "--out", out, "--json")
    assert r.code == 0, r.stderr
    assert json.loads(r.stdout)["skipped"] == {".md": 1}
    assert len(table(out)) == 2


def test_a_copy_of_a_log_is_one_flight_read_once(tmp_path, flight_logs):
    a = shutil.copy(flight_logs[0], tmp_path / "a.mcap")
    b = shutil.copy(flight_logs[0], tmp_path / "copy-of-a.mcap")
    out = tmp_path / "t.parquet"
    r = _batch(a, b, "--out", out, "--json")
    assert r.code == 0, r.stderr
    assert json.loads(r.stdout)["duplicates"] == 1
    assert [row["source"] for row in table(out)] == [str(a)]


def test_the_row_holds_the_replay_summary_figures(tmp_path, flight_logs):
    log = flight_logs[0]
    out = tmp_path / "t.parquet"
    assert _batch(log, "--out", out).code == 0
    (row,) = table(out)
    r = run_cli(["replay", str(log), "--headless", "--json"])
    summary = json.loads(r.stdout)
    assert row["status"] == "ok"
    assert row["duration_s"] == pytest.approx(summary["log_duration_s"], rel=1e-12)
    for name in ("consumed_model_as", "consumed_measured_as"):
        assert row[name] == pytest.approx(summary[name], rel=1e-12)
    for name in ("airborne_s", "distance_m", "energy_j", "charge_as"):  # where it gives them
        expected = summary.get(name)
        assert row[name] == (None if expected is None else pytest.approx(expected, rel=1e-12))
    assert row["current_error_mean_a"] == pytest.approx(summary["current_error_mean_a"], rel=1e-12)
    assert row["consumed_error_as"] == pytest.approx(summary["consumed_error_as"], rel=1e-12)
    assert row["load_source"] == summary["load_source"]
    assert row["truth_vehicle"] == summary["truth_profile"]["name"]
    assert row["system_id"] == 1 and row["vehicle_id"] == "sys1"
    import hashlib

    assert row["sha256"] == hashlib.sha256(log.read_bytes()).hexdigest()
    # a short flight has no truth of its end: null, and the reason is the replay's
    why = json.loads(row["not_available"])
    assert row["prediction_error_pct"] is None
    assert why["prediction_error_pct"] == summary["not_available"]["max_abs_error_pct_after_20pct"]
    # the pack columns are the fleet's pack health of the log (uav_energy.fleet.pack_health)
    from uav_energy.commands.batch_cmd import monitor_defaults
    from uav_energy.commands.monitor_args import monitor_config
    from uav_energy.fleet.pack_health import estimate_pack_health

    health = estimate_pack_health(log, monitor_config(monitor_defaults(), "survey"))
    assert row["pack_from"] == "pack health"
    for name in ("capacity_as", "capacity_std_as", "internal_resistance_ohm"):
        expected = getattr(health, name)
        assert row[name] == (None if expected is None else pytest.approx(expected, rel=1e-12))
    assert (row["internal_resistance_note"], row["capacity_note"]) == health.notes
    if row["internal_resistance_ohm"] is None:  # R_int 0: the voltage does not sag
        assert why["internal_resistance_ohm"] == f"pack health: {health.notes[0]}"


def test_calibrate_fills_the_capacity_with_its_uncertainty_and_says_why_a_figure_is_left_null(
    tmp_path, flight_logs
):
    out = tmp_path / "t.parquet"
    assert _batch(*flight_logs[:2], "--out", out, "--calibrate").code == 0
    for row in table(out):
        assert row["calibrated"] is True and row["pack_from"] == "calibration"
        assert row["capacity_std_as"] > 0
        # the simulator drew the capacity; the fit from 60 s of flight finds it within 10%
        assert row["capacity_as"] == pytest.approx(row["truth_capacity_as"], rel=0.10)
        # the simulator's pack voltage does not sag (R_int 0): nothing to identify, and said
        assert row["internal_resistance_ohm"] is None
        assert json.loads(row["not_available"])["internal_resistance_ohm"].startswith("calibration")
        assert row["internal_resistance_note"].startswith("not identifiable")
        assert row["capacity_note"]  # the fit's own words


def test_every_column_of_the_contract_is_in_the_parquet_schema_with_its_type(tmp_path, flight_logs):
    import pyarrow as pa
    import pyarrow.parquet as pq

    out = tmp_path / "t.parquet"
    assert _batch(flight_logs[0], "--out", out).code == 0
    schema = pq.read_schema(out)
    contract = [
        "source", "sha256", "log_kind", "status", "error", "uav_energy_version", "system_id",
        "autopilot_uid", "board", "serial", "vehicle_id", "start_time", "duration_s",
        "airborne_s", "distance_m", "energy_j", "charge_as", "hover_time_s", "hover_energy_j",
        "hover_charge_as", "cruise_time_s", "cruise_energy_j", "cruise_charge_as",
        "climb_time_s", "climb_energy_j", "climb_charge_as", "descent_time_s",
        "descent_energy_j", "descent_charge_as", "hover_current_a", "hover_power_w",
        "load_source", "current_error_mean_a", "consumed_error_as", "capacity_as",
        "capacity_std_as", "internal_resistance_ohm", "internal_resistance_std_ohm",
        "prediction_error_pct",
    ]  # fmt: skip
    assert set(contract) <= set(schema.names)
    assert schema.names == list(COLUMNS) and schema == arrow_schema()
    assert schema.field("start_time").type == pa.timestamp("us", tz="UTC")
    assert schema.field("system_id").type == pa.int64()
    assert schema.field("status").type == pa.string()


def test_the_table_reads_in_duckdb(tmp_path, flight_logs):
    duckdb = pytest.importorskip("duckdb")  # optional: not a dependency
    out = tmp_path / "t.parquet"
    assert _batch(*flight_logs[:2], "--out", out).code == 0
    got = duckdb.sql(
        f"SELECT vehicle_id, count(*), sum(consumed_model_as) FROM '{out}' WHERE status = 'ok' GROUP BY 1"
    ).fetchall()
    rows = table(out)
    assert got == [("sys1", 2, pytest.approx(sum(r["consumed_model_as"] for r in rows)))]


def test_an_existing_table_is_kept_without_resume(tmp_path, flight_logs):
    out = tmp_path / "t.parquet"
    out.write_bytes(b"an earlier table")
    r = _batch(flight_logs[0], "--out", out)
    assert r.code == 2
    assert "the table exists" in r.stderr and "--resume" in r.stderr
    assert out.read_bytes() == b"an earlier table"


def test_the_table_is_never_written_over_a_log(tmp_path, flight_logs):
    log = shutil.copy(flight_logs[0], tmp_path / "a.mcap")
    r = _batch(tmp_path, "--out", log, "--resume", inputs=[log])
    assert r.code == 2 and "is the input" in r.stderr


def test_resume_refuses_a_table_made_with_other_settings(tmp_path, flight_logs):
    out = tmp_path / "t.parquet"
    assert _batch(flight_logs[0], "--out", out).code == 0
    r = _batch(flight_logs[0], "--out", out, "--resume", "--calibrate")
    assert r.code == 2 and "were made with profile phantom2-e300;" in r.stderr


def test_resume_of_a_file_that_is_not_a_table_is_one_line(tmp_path, flight_logs):
    out = tmp_path / "t.parquet"
    out.write_bytes(b"not parquet")
    r = _batch(flight_logs[0], "--out", out, "--resume")
    assert r.code == 2 and len(r.stderr.strip().splitlines()[-1:]) == 1
    assert "cannot be read as a Parquet table" in r.stderr


def test_paths_that_hold_no_log_are_one_line(tmp_path):
    (tmp_path / "a.md").write_text("x")
    r = _batch(tmp_path, "--out", tmp_path / "t.parquet")
    assert r.code == 2
    assert "no log to read (1 file not logs skipped (.md 1))" in r.stderr
    r = _batch(tmp_path / "missing", "--out", tmp_path / "t.parquet")
    assert r.code == 2 and "no such file or folder" in r.stderr


def test_without_the_fleet_extra_batch_says_which_extra_to_install(
    tmp_path, flight_logs, monkeypatch
):
    with monkeypatch.context() as m:
        m.setitem(sys.modules, "pyarrow", None)  # `import pyarrow` raises ImportError
        r = _batch(flight_logs[0], "--out", tmp_path / "t.parquet")
    assert r.code == 2
    (line,) = r.stderr.splitlines()
    assert line.startswith("uav-energy: error: uav-energy batch needs the optional extra 'fleet'")
    assert "pip install 'uav-energy[fleet]'" in line
    with monkeypatch.context() as m:
        m.setitem(sys.modules, "distributed", None)  # the engine alone missing
        r = run_cli(["batch", str(flight_logs[0]), "--out", str(tmp_path / "t.parquet")])
    assert r.code == 2 and "(distributed cannot be imported" in r.stderr
    assert not (tmp_path / "t.parquet").exists()


def test_fsspec_urls_are_read_as_local_paths_are(tmp_path, flight_logs):
    fsspec = pytest.importorskip("fsspec")
    folder = tmp_path / "logs"
    folder.mkdir()
    local = [shutil.copy(p, folder / p.name) for p in flight_logs[:2]]
    (folder / "notes.md").write_text("x")
    mem = fsspec.filesystem("memory")
    for p in local:  # object storage, as far as the batch can tell
        mem.pipe(f"/bucket/logs/{os.path.basename(p)}", Path(p).read_bytes())
    mem.pipe("/bucket/logs/notes.md", b"x")
    try:
        tables = {}
        for name, path in (
            ("local", folder),
            ("file", folder.as_uri()),
            ("memory", "memory://bucket/logs"),
        ):
            out = tmp_path / f"{name}.parquet"
            r = _batch(path, "--out", out, "--json")
            assert r.code == 0, r.stderr
            assert json.loads(r.stdout)["skipped"] == {".md": 1}
            tables[name] = table(out)
        strip = {"source", "run_id", "processed_at", "task_wall_s", "worker"}

        def figures(rows):  # type: ignore[no-untyped-def]
            return [{k: v for k, v in row.items() if k not in strip} for row in rows]

        assert [r["status"] for r in tables["local"]] == ["ok", "ok"]
        assert figures(tables["file"]) == figures(tables["local"])
        assert figures(tables["memory"]) == figures(tables["local"])
        assert tables["memory"][0]["source"].startswith("memory://")
        r = _batch("memory://bucket/none", "--out", tmp_path / "x.parquet")
        assert r.code == 2 and "memory://bucket/none: no such file or folder" in r.stderr
    finally:
        mem.rm("/bucket", recursive=True)


def test_a_log_the_engine_could_not_run_is_an_error_row_that_says_so(tmp_path, flight_logs):
    from uav_energy.fleet.engine import _engine_failure
    from uav_energy.fleet.inputs import LogInput
    from uav_energy.fleet.tasks import BatchSettings
    from uav_energy.model.params import PHANTOM2_E300

    distributed = pytest.importorskip("distributed")
    settings = BatchSettings(make_config=lambda _: None, vehicle=PHANTOM2_E300, run_id="r")  # type: ignore[arg-type,return-value]
    log = LogInput(str(flight_logs[0]), "ab" * 32)
    row = _engine_failure(log, settings, distributed.KilledWorker("task", "worker", 3))
    assert (row.status, row.sha256, row.log_kind, row.run_id) == ("error", "ab" * 32, "mcap", "r")
    assert (
        row.error
        == f"{flight_logs[0]}: the worker running it died each time it was tried (out of memory? a crash?)"
    )
    other = _engine_failure(log, settings, RuntimeError("lost"))
    assert other.error is not None and other.error.endswith("(RuntimeError: lost)")
