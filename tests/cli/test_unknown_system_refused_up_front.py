"""``replay LOG --sysid N`` for a system the log does not hold is refused before the replay,
in one line and with nothing else printed (issue 15). It was refused only after the whole
replay, after its progress lines and its summary table.

A log with raw frames says which systems it holds from their headers: a pass over them,
about a twentieth of a replay's time, and it stops at the first frame of the system asked
for. A log without raw frames (decoded JSON topics only) cannot say so cheaply: it is
replayed, and the progress is held back until the system asked for has been heard from,
so the error is not preceded by a bar that ran to the end."""

from __future__ import annotations

import json
from pathlib import Path

from mcap.reader import make_reader
from mcap.writer import Writer

from tests.cli_guard import run_cli

ROOT = Path(__file__).resolve().parents[2]
SURVEY = ROOT / "replay_logs" / "survey_drain.mcap"
OLD = b"an older export, to be kept"


def test_a_system_the_log_does_not_hold_is_refused_before_the_replay(monkeypatch):
    from uav_energy import pipeline

    def no_replay(*_args, **_kwargs):
        raise AssertionError("the replay ran")

    monkeypatch.setattr(pipeline, "replay_log", no_replay)
    r = run_cli(["replay", SURVEY, "--headless", "--sysid", "99"])
    assert r.code == 2, r.stderr
    assert r.stdout == ""
    assert r.stderr.splitlines() == [
        f"uav-energy: error: {SURVEY}: no messages from system 99; the log has systems 1 "
        "(hint: give --sysid one of them, or leave it out to follow the first vehicle)"
    ]


def test_the_json_summary_is_not_printed_either():
    r = run_cli(["replay", SURVEY, "--headless", "--json", "--sysid", "7"])
    assert r.code == 2 and r.stdout == "", r.stderr
    assert len(r.stderr.splitlines()) == 1 and "no messages from system 7" in r.stderr


def test_an_older_export_is_left_as_it_was_and_no_partial_file_is_made(tmp_path):
    out = tmp_path / "old.mcap"
    out.write_bytes(OLD)
    r = run_cli(["replay", SURVEY, "--headless", "--export", out, "--sysid", "42"])
    assert r.code == 2, r.stderr
    assert out.read_bytes() == OLD and sorted(p.name for p in tmp_path.iterdir()) == ["old.mcap"]


def test_the_system_the_log_holds_is_replayed_as_before():
    r = run_cli(["replay", SURVEY, "--headless", "--end", "20", "--sysid", "1"])
    assert r.code == 0, r.stderr
    assert any(ln.startswith("replay [") for ln in r.stderr.splitlines())


def _json_only(path: Path) -> Path:
    """The survey log without its raw channel: only the decoded JSON topics."""
    with open(SURVEY, "rb") as src, open(path, "wb") as dst:
        w = Writer(dst)
        w.start()
        channels: dict[int, int] = {}
        for schema, channel, message in make_reader(src).iter_messages():
            if channel.topic == "/mavlink/raw":
                continue
            if channel.id not in channels:
                sid = w.register_schema(schema.name, schema.encoding, schema.data)
                channels[channel.id] = w.register_channel(
                    channel.topic, channel.message_encoding, sid
                )
            w.add_message(
                channels[channel.id],
                log_time=message.log_time,
                data=message.data,
                publish_time=message.publish_time,
            )
        w.finish()
    return path


def test_a_log_without_raw_frames_shows_no_progress_before_the_error(tmp_path):
    log = _json_only(tmp_path / "decoded.mcap")
    first = json.loads(run_cli(["replay", log, "--headless", "--json", "--end", "5"]).stdout)
    assert first["predictions"] > 0  # the log replays
    r = run_cli(["replay", log, "--headless", "--sysid", "99"])
    assert r.code == 1, r.stderr
    assert not [ln for ln in r.stderr.splitlines() if ln.startswith("replay [")], r.stderr
    assert r.stderr.splitlines() == [
        "uav-energy: error: no messages from system 99; the log has systems 1"
    ]
