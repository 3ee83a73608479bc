"""tools/bench_pipeline.py --quick runs end to end: it makes its 10-minute log, times the
standard-tools baseline, our replay and the old baseline as whole processes, and prints the
ratios (no timing is asserted: a shared machine's figures say nothing about the code)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_quick_bench_prints_the_ratios_against_both_baselines(tmp_path):
    done = subprocess.run(
        [
            sys.executable,
            str(ROOT / "tools" / "bench_pipeline.py"),
            "--quick",
            "--work",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "PYTHONPATH": str(ROOT / "src")},
    )
    assert done.returncode == 0, done.stderr[-2000:]
    out = done.stdout
    print(out)
    assert "2 rounds interleaved" in out
    ratio = re.search(
        r"ratio baseline / ours: best-of (\d+\.\d+), median of rounds (\d+\.\d+)", out
    )
    assert ratio is not None, out
    assert float(ratio.group(1)) > 0.0 and float(ratio.group(2)) > 0.0
    assert re.search(r"old baseline \(\+ our decoder to samples\) best \d+\.\d+ s: ratio", out)
    # the baseline parsed every frame of the log, and the replay exported into the cache
    assert int(re.search(r"(\d+) messages\)", out).group(1)) > 10_000
    assert (tmp_path / "flight_10min_default.mcap").is_file()
    assert not (tmp_path / "export_bench.mcap").exists()  # the bench's export is removed
