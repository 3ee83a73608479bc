"""`live` with nothing arriving says where it listens, that no heartbeat has come (every few
seconds), and ends with a clear line and a non-zero exit (issue 15, finding 8)."""

from __future__ import annotations

import re
import socket
import threading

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


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _send_while(port: int, payloads: list[bytes], done: threading.Event) -> threading.Thread:
    """Send ``payloads`` over and over to the port until ``done`` (a bounded loop: 0.5 s
    apart at most 40 rounds)."""

    def loop() -> None:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
            for _ in range(40):
                if done.wait(0.05):
                    return
                for p in payloads:
                    tx.sendto(p, ("127.0.0.1", port))

    thread = threading.Thread(target=loop, daemon=True)
    thread.start()
    return thread


def _live_receiving(payloads: list[bytes], *extra: str):
    port = _free_udp_port()
    done = threading.Event()
    thread = _send_while(port, payloads, done)
    try:
        r = run_cli(
            [
                "live",
                "--headless",
                "--connect",
                f"udpin:127.0.0.1:{port}",
                "--duration",
                "1.0",
                "--no-mission-download",
                *extra,
            ]
        )
    finally:
        done.set()
        thread.join(5)
    return port, r


def test_live_receiving_only_garbage_says_what_arrived_and_that_none_was_mavlink():
    """It said 'nothing arrived', which sends the user looking for a network fault when
    the datagrams did arrive: they were not MAVLink (another protocol, another port's
    traffic)."""
    port, r = _live_receiving([b"GET / HTTP/1.1\r\n\r\n", b"\x00" * 40])
    assert r.code == 1, r.stderr
    assert "Traceback" not in r.stderr
    m = re.fullmatch(
        rf"uav-energy: error: (\d+) datagrams \((\d+) bytes\) arrived on udpin:127.0.0.1:{port} "
        r"in \d+\.\d s, but none was a valid MAVLink frame \(hint: (.*)\)",
        r.stderr.splitlines()[-1],
    )
    assert m, r.stderr.splitlines()[-1]
    datagrams, size, hint = int(m[1]), int(m[2]), m[3]
    assert datagrams >= 2 and size >= 58 and size % 58 == 0 and datagrams % 2 == 0
    assert "port" in hint and "protocol" in hint and "MAVLink 1" in hint and "signing" in hint
    assert "nothing arrived" not in r.stderr


def test_live_requiring_signing_and_receiving_unsigned_frames_says_so():
    from uav_energy.mavlink.dialect import mavlink

    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    beat = mavlink.MAVLink_heartbeat_message(2, 3, 0, 0, 3, 3).pack(mav)
    _, r = _live_receiving([bytes(beat)], "--signing-key", "00" * 32)
    assert r.code == 1, r.stderr
    last = r.stderr.splitlines()[-1]
    assert "datagrams" in last and "none was a valid MAVLink frame" in last, last
    assert "unsigned or wrongly signed" in last, last
