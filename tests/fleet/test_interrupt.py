"""Ctrl-C in the middle of a batch keeps what was done, in a whole file; ``--resume`` does
the rest, and no log twice."""

from __future__ import annotations

import signal
import subprocess
import time
from collections import Counter

import pytest

from tests.cli_guard import GuardedProcess, run_process
from tests.fleet.conftest import cli, src_env, table

pytest.importorskip("distributed", reason="the fleet extra (pip install 'uav-energy[fleet]')")

GIVE_UP_S = 180.0
"""How long the first rows may take on a busy machine (the test's limit, not a figure)."""


def _first_rows(out, proc) -> int:  # type: ignore[no-untyped-def]
    """Poll the table until it holds rows (it is written whole, beside and renamed)."""
    deadline = time.monotonic() + GIVE_UP_S
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            pytest.fail(f"the batch ended ({proc.returncode}) before it was interrupted")
        if out.exists():
            return len(table(out))
        time.sleep(0.05)
    pytest.fail(f"no row in {GIVE_UP_S:g} s")


@pytest.mark.parametrize(
    "engine",
    [["--workers", "2"], ["--workers", "0"]],  # issue 20's acceptance: both run in make test
    ids=["dask", "one-process"],
)
def test_sigint_keeps_the_rows_done_and_resume_does_the_rest_once_each(
    tmp_path, log_folder, engine
):
    logs = sorted(log_folder.iterdir())
    out = tmp_path / "flights.parquet"
    argv = cli("batch", log_folder, "--out", out, *engine)
    with GuardedProcess(
        argv, inputs=logs, env=src_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    ) as proc:
        assert _first_rows(out, proc) >= 1
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=GIVE_UP_S)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert "not done" in stdout  # the outcome is printed, with what is left
    assert "interrupted:" in stderr.splitlines()[-1] and "--resume" in stderr.splitlines()[-1]
    first = table(out)  # a whole table: it reads
    assert 1 <= len(first) < len(logs), "interrupted before the end"
    assert all(r["status"] == "ok" for r in first)
    assert not list(tmp_path.glob("*.partial-*")), "no half-written table left beside it"

    resumed = run_process(
        cli("batch", log_folder, "--out", out, "--resume", *engine), inputs=logs, env=src_env()
    )
    assert resumed.returncode == 0, resumed.stderr
    full = table(out)
    assert len(full) == len(logs)
    assert Counter(r["sha256"] for r in full).most_common(1)[0][1] == 1  # no log twice
    # the first run's rows were kept as they were, not done again
    by_source = {r["source"]: r for r in full}
    for row in first:
        assert by_source[row["source"]] == row
    runs = Counter(r["run_id"] for r in full)
    assert len(runs) == 2 and runs[first[0]["run_id"]] == len(first)
