"""A replay that can do nothing says why and exits non-zero, instead of "0 / 0 / 0" and exit
0 (issue 15, finding 5); a bar reaches 100% only on success (finding 9)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.cli_guard import run_cli

ROOT = Path(__file__).resolve().parents[2]
SURVEY = ROOT / "replay_logs" / "survey_drain.mcap"


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        (["--start", "10000"], ["--start 10000 s is past the end", "the log ends at 607.5 s"]),
        (["--start", "300", "--end", "100"], ["--end 100 s is not after --start 300 s"]),
        (["--start", "607.6"], ["past the end"]),
    ],
)
def test_an_empty_window_is_refused_before_the_replay(extra, words):
    r = run_cli(["replay", SURVEY, "--headless", *extra])
    assert r.code == 2, r.stderr
    assert len(r.error_lines) == 1 and r.stdout == "", r.stderr
    for w in words:
        assert w in r.error_lines[0]


def test_an_unknown_system_id_names_the_systems_the_log_has():
    """Before the replay, now: tests/cli/test_unknown_system_refused_up_front.py."""
    r = run_cli(["replay", SURVEY, "--headless", "--sysid", "99"])
    assert r.code == 2
    assert r.error_lines[-1].startswith(
        f"uav-energy: error: {SURVEY}: no messages from system 99; the log has systems 1"
    )


def test_the_json_summary_says_why_nothing_was_done(tmp_path):
    out = tmp_path / "predictions.mcap"
    assert run_cli(["replay", SURVEY, "--headless", "--end", "5", "--export", out]).code == 0
    r = run_cli(["replay", out, "--headless", "--json"])
    assert r.code == 1
    s = json.loads(r.stdout)
    assert s["predictions"] == 0 and "the log holds no MAVLink messages" in s["nothing_done"]


def test_an_export_of_predictions_is_not_taken_for_a_flight_log(tmp_path):
    out = tmp_path / "predictions.mcap"
    assert run_cli(["replay", SURVEY, "--headless", "--end", "5", "--export", out]).code == 0
    r = run_cli(["replay", out, "--headless"])
    assert r.code == 1
    assert r.error_lines[-1] == (
        "uav-energy: error: the log holds no MAVLink messages (it is an export of "
        "predictions: replay the log they were made from)"
    )


def test_a_window_between_messages_says_it_holds_none():
    # ESC telemetry comes at 10 Hz, positions at 4 Hz...: a 1 ms window can hold nothing
    r = run_cli(["replay", SURVEY, "--headless", "--start", "100.0001", "--end", "100.0002"])
    if r.code == 0:
        pytest.skip("a message fell in the window")
    assert r.code == 1
    assert r.error_lines[-1] == (
        "uav-energy: error: the log has no messages between 100.0001 s and 100.0002 s"
    )


def test_the_progress_bar_reaches_100_on_success_and_not_on_failure(tmp_path):
    ok = run_cli(["replay", SURVEY, "--headless"])
    assert ok.code == 0
    bars = [ln for ln in ok.stderr.splitlines() if ln.startswith("replay [")]
    assert bars[-1].endswith("100.0%")
    cut = tmp_path / "cut.mcap"
    data = SURVEY.read_bytes()
    cut.write_bytes(data[: len(data) // 2])  # a log cut short: the replay stops in it
    bad = run_cli(["replay", cut, "--headless"])
    assert bad.code == 2, bad.stderr
    bars = [ln for ln in bad.stderr.splitlines() if ln.startswith("replay [")]
    assert bars and not bars[-1].endswith("100.0%")
    assert bad.error_lines[-1].startswith("uav-energy: error:")
