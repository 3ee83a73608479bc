"""The same rows whichever engine runs the tasks: a Dask scheduler and two workers started
here on loopback, a local cluster, and the calling process alone."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.cli_guard import run_cli
from tests.fleet.conftest import src_env, table, without_timing

pytest.importorskip("distributed", reason="the fleet extra (pip install 'uav-energy[fleet]')")

START_TIMEOUT_S = 120.0
"""How long the scheduler and its workers may take to come up on a busy machine (a limit
for the test to give up, not a figure it checks)."""


def _dask(*args: str) -> list[str]:
    script = Path(sys.executable).with_name("dask")
    if script.exists():
        return [str(script), *args]
    return [sys.executable, "-m", "dask", *args]


def _wait_for(what: str, ready, proc: subprocess.Popen) -> None:  # type: ignore[no-untyped-def]
    deadline = time.monotonic() + START_TIMEOUT_S
    while not ready():
        if proc.poll() is not None:
            pytest.fail(f"{what} ended with {proc.returncode}: {proc.stderr.read()[-2000:]}")
        if time.monotonic() > deadline:
            pytest.fail(f"{what} did not come up in {START_TIMEOUT_S:g} s")
        time.sleep(0.1)


@pytest.fixture
def scheduler(tmp_path):
    """A scheduler and two single-threaded workers on loopback; yields its address."""
    from distributed import Client

    info = tmp_path / "scheduler.json"
    procs = [
        subprocess.Popen(
            _dask(
                "scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                "0",
                "--scheduler-file",
                str(info),
                "--no-dashboard",
                "--dashboard-address",
                "127.0.0.1:0",
            ),
            env=src_env(),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
    ]
    try:
        _wait_for("dask scheduler", lambda: info.exists() and info.stat().st_size > 0, procs[0])
        address = json.loads(info.read_text())["address"]
        for _ in range(2):
            procs.append(
                subprocess.Popen(
                    _dask(
                        "worker",
                        "--scheduler-file",
                        str(info),
                        "--nworkers",
                        "1",
                        "--nthreads",
                        "1",
                        "--no-dashboard",
                    ),
                    env=src_env(),
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                )
            )
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=START_TIMEOUT_S)
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


# ~30 s (a scheduler, two workers and a local cluster come up): issue 20's acceptance, so it
# runs in make test, not only in make test-slow
def test_a_scheduler_with_two_workers_a_local_cluster_and_one_process_give_the_same_rows(
    tmp_path, log_folder, scheduler
):
    outs = {
        "scheduler": ["--scheduler", scheduler],
        "local cluster": ["--workers", "2"],
        "one process": ["--workers", "0"],
    }
    logs = sorted(log_folder.iterdir())
    tables = {}
    for name, engine in outs.items():
        out = tmp_path / f"{name.replace(' ', '_')}.parquet"
        r = run_cli(["batch", str(log_folder), "--out", str(out), *engine], inputs=logs)
        assert r.code == 0, r.stderr
        tables[name] = table(out)
    reference = tables["one process"]
    assert len(reference) == len(logs)
    assert all(row["status"] == "ok" for row in reference), [r["error"] for r in reference]
    for name in ("scheduler", "local cluster"):
        assert without_timing(tables[name]) == without_timing(reference), name
    # the scheduler's two workers both did logs; one process did them all itself
    assert len({r["worker"] for r in tables["scheduler"]}) == 2
    assert len({r["worker"] for r in reference}) == 1


def test_an_unreachable_scheduler_is_one_line_and_exit_2(tmp_path, flight_logs):
    out = tmp_path / "t.parquet"
    r = run_cli(
        ["batch", str(flight_logs[0]), "--out", str(out), "--scheduler", "tcp://127.0.0.1:9"]
    )
    assert r.code == 2
    last = r.stderr.splitlines()[-1]
    assert last.startswith("uav-energy: error: --scheduler tcp://127.0.0.1:9: cannot connect")
    assert not out.exists()


def test_a_local_cluster_of_two_workers_gives_the_rows_of_one_process(tmp_path, flight_logs):
    logs = flight_logs[:3]
    rows = {}
    for name, engine in (("cluster", ["--workers", "2"]), ("process", ["--workers", "0"])):
        out = tmp_path / f"{name}.parquet"
        r = run_cli(["batch", *map(str, logs), "--out", str(out), *engine])
        assert r.code == 0, r.stderr
        rows[name] = table(out)
    assert [r["status"] for r in rows["process"]] == ["ok"] * len(logs)
    assert without_timing(rows["cluster"]) == without_timing(rows["process"])
    assert {r["worker"] for r in rows["cluster"]}.isdisjoint({r["worker"] for r in rows["process"]})
