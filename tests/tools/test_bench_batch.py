"""The batch benchmark runs end to end on a few logs and reports what it says it does:
the throughput of each worker count, their ratio, the same without Dask, and the engine's
cost per task (the figures themselves depend on the machine: not checked)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.fleet.conftest import src_env

pytest.importorskip("distributed", reason="the fleet extra (pip install 'uav-energy[fleet]')")
ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow  # two local clusters come up
def test_the_batch_benchmark_reports_throughput_ratio_and_overhead(tmp_path):
    cmd = [sys.executable, str(ROOT / "tools" / "bench_batch.py"), "--work", str(tmp_path)]
    cmd += ["--logs", "3", "--flight-s", "5", "--workers", "1,2", "--noop", "20", "--json"]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=src_env(), timeout=600)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert [r["workers"] for r in out["runs"]] == [1, 2]
    assert all(r["logs"] == 3 and r["logs_per_s"] > 0 for r in out["runs"])
    assert out["ratio_to_first"][0] == 1.0
    assert out["ratio_to_first"][1] == pytest.approx(
        out["runs"][1]["logs_per_s"] / out["runs"][0]["logs_per_s"]
    )
    assert out["in_process"]["logs"] == 3
    assert out["per_task"]["tasks"] == 20 and out["per_task"]["engine_us"] > 0
    assert len(list((tmp_path / "logs-5s").glob("*.mcap"))) == 3  # made once, kept
