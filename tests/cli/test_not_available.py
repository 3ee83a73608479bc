"""Never a silent n/a (issue 18): every n/a of a replay's summary says which input is missing
and what to give, and --json carries the same reasons for every figure that is null."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.cli_guard import run_cli

ROOT = Path(__file__).resolve().parents[2]
LOGS = ROOT.parent / "shared" / "logs"
CASES = [
    ROOT / "replay_logs" / "paper_experiment.mcap",  # truth beyond the log's end
    LOGS / "ardupilot_copter3.6.7_quad_mission_battery_discuss39722.bin",  # current only
    LOGS / "px4_v1.9_uavcan_quad_esc_rpm_auterion.ulg",  # ESC rpm, no truth
]
FIGURES = (
    "consumed_model_as",
    "consumed_measured_as",
    "consumed_error_as",
    "current_error_mean_a",
    "current_error_max_abs_a",
    "truth_empty_time_s",
    "monitor_empty_time_s",
    "max_abs_error_pct_after_20pct",
)


@pytest.mark.parametrize("log", CASES, ids=lambda p: p.name)
def test_every_na_in_the_summary_and_the_json_says_why(log):
    if not log.exists():
        pytest.skip("the real logs in ../shared/logs are not here")
    r = run_cli(["replay", log, "--headless"])
    assert r.code == 0, r.stderr
    bare = [ln for ln in r.stdout.splitlines() if ln.rstrip().endswith("n/a") or "n/a " in ln]
    assert not bare, bare
    assert any("n/a: " in ln for ln in r.stdout.splitlines())  # the case has some n/a
    s = json.loads(run_cli(["replay", log, "--headless", "--json"]).stdout)
    na = s["not_available"]
    for key in FIGURES:
        assert (s[key] is None) == (key in na), key
    for key, value in s["predicted_end_at"].items():
        assert (value is None) == (f"predicted_end_at.{key}" in na), key
    for key in ("remaining_flight_time_s", "mission_feasible", "measured_current_a"):
        assert (s["last"][key] is None) == (f"last.{key}" in na), key
    assert all(isinstance(v, str) and len(v) > 15 for v in na.values())


def test_a_log_shorter_than_the_checkpoints_says_where_it_ends():
    s = json.loads(run_cli(["replay", CASES[0], "--headless", "--json"]).stdout)
    assert s["not_available"]["predicted_end_at.20%"].startswith("the log ends at 60.0 s")
    assert "flight time until empty" in s["not_available"]["max_abs_error_pct_after_20pct"]


def test_a_short_window_says_the_window_holds_nothing_not_the_log():
    """(a hostile run: --end 0.01 said "the log has no measured battery current")"""
    s = json.loads(run_cli(["replay", CASES[0], "--headless", "--json", "--end", "0.01"]).stdout)
    reasons = [v for v in s["not_available"].values() if "the log has no" in v]
    assert reasons and all("in the replayed window 0-0.01 s" in v for v in reasons)


@pytest.mark.parametrize("log", CASES, ids=lambda p: p.name)
def test_every_summary_row_is_a_label_and_a_value(log):
    """(the import's warnings were printed as unlabelled continuation rows, which broke a
    reader that splits "label  value")"""
    if not log.exists():
        pytest.skip("the real logs in ../shared/logs are not here")
    r = run_cli(["replay", log, "--headless"])
    for line in r.stdout.splitlines():
        parts = line.strip().split("  ", 1)
        assert len(parts) == 2 and parts[0].strip() and parts[1].strip(), line
