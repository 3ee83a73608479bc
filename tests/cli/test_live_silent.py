"""`live` with nothing arriving says where it listens, that no heartbeat has come (every few
seconds), and ends with a clear line and a non-zero exit (issue 15, finding 8)."""

from __future__ import annotations

import re

from tests.cli_guard import run_cli
from uav_energy.commands import live_cmd


def test_live_with_nothing_arriving_says_so_and_fails(monkeypatch):
    monkeypatch.setattr(live_cmd, "WAIT_NOTE_EVERY_S", 0.2)  # seconds, not the 5 s a user sees
    r = run_cli(["live", "--headless", "--connect", "udpin:127.0.0.1:0", "--duration", "0.9"])
    assert r.code == 1
    lines = r.stderr.splitlines()
    assert lines[0] == "live: listening on udpin:127.0.0.1:0 for the first vehicle; Ctrl-C to stop"
    waits = [ln for ln in lines if ln.startswith("live: no heartbeat yet after")]
    assert 2 <= len(waits) <= 5, lines  # one every 0.2 s of 0.9 s
    assert re.fullmatch(
        r"uav-energy: error: nothing arrived on udpin:127.0.0.1:0 in \d+\.\d s \(hint: .*\)",
        lines[-1],
    ), lines[-1]
    assert "Traceback" not in r.stderr
    # the summary line has no unrounded numbers and no "None"
    assert re.fullmatch(
        r"live: 0 frames, 0 predictions in \d+\.\d s; mission not downloaded; remaining n/a; "
        r"data no data, energy unknown",
        r.stdout.strip(),
    ), r.stdout
