"""The bundled replay logs are what tools/make_replay_logs.py makes, byte for byte, and
their README states the truth each file carries."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

from uav_energy.logfile.reader import LogReader

ROOT = Path(__file__).resolve().parents[2]


def test_replay_logs_regenerate_identically():
    out = subprocess.run(
        [sys.executable, str(ROOT / "tools" / "make_replay_logs.py"), "--check"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert out.returncode == 0, out.stderr


def test_readme_truth_matches_each_files_metadata():
    readme = (ROOT / "replay_logs" / "README.md").read_text()
    rows = re.findall(r"\| `([^`]+\.mcap)` \|[^|]+\| ([0-9.]+) s \|", readme)
    assert len(rows) >= 2
    for name, truth in rows:
        with LogReader(ROOT / "replay_logs" / name) as r:
            meta = r.summary().metadata
            summary = [d for t, _, d in r.json_messages(topics=["/truth/summary"])]
        assert abs(float(meta["truth_empty_time_s"]) - float(truth)) < 1e-3
        if summary and summary[-1]["empty_time_s"] is not None:
            # the recorded run and the truth run step differently through the legs, where the
            # DLC harvest is sampled per physics step: they agree to ~1e-7 s in 600 s
            assert abs(summary[-1]["empty_time_s"] - float(meta["truth_empty_time_s"])) < 1e-5
