"""MAVLink 2 signing on the monitor's side: with a key, unsigned, wrongly signed and replayed
frames are rejected and counted; 10,000 forged frames, none accepted."""

from __future__ import annotations

import socket
import time

from uav_energy.mavlink.dialect import mavlink
from uav_energy.sources.live import LiveSource

KEY = bytes(range(32))
WRONG = bytes(range(1, 33))


def _signed(key: bytes, sysid: int = 1) -> mavlink.MAVLink:
    mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=1)
    mav.signing.secret_key = key
    mav.signing.link_id = 0
    mav.signing.sign_outgoing = True
    mav.signing.timestamp = int((time.time() - 1420070400) * 100000)
    return mav


def _hb(mav: mavlink.MAVLink) -> bytes:
    return mavlink.MAVLink_heartbeat_message(2, 3, 0, 0, 4, 3).pack(mav)


def test_a_forged_future_timestamp_does_not_lock_out_the_genuine_vehicle():
    # pymavlink stores a stream's timestamp before checking the signature; our adapter
    # keeps it only for verified frames
    src = LiveSource("udpin:127.0.0.1:0", signing_key=KEY, request_mission=False)
    port = src.link.conn.port.getsockname()[1]
    forger = _signed(WRONG)
    forger.signing.timestamp += 10**12
    genuine = _signed(KEY)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
        tx.sendto(_hb(forger), ("127.0.0.1", port))
        time.sleep(0.05)
        tx.sendto(_hb(genuine), ("127.0.0.1", port))
        time.sleep(0.05)
    got = [it for it in src.poll() if it.msg is not None]
    src.close()
    assert len(got) == 1 and src.link.stats.bad_signature == 1


def test_forged_unsigned_and_replayed_frames_are_never_accepted():
    src = LiveSource("udpin:127.0.0.1:0", signing_key=KEY, request_mission=False)
    port = src.link.conn.port.getsockname()[1]
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    unsigned = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    forger = _signed(WRONG)
    genuine = _signed(KEY)
    good = _hb(genuine)
    sent_bad = 0
    accepted = 0
    for i in range(10_000):
        frame = _hb(forger) if i % 2 else _hb(unsigned)
        tx.sendto(frame, ("127.0.0.1", port))
        sent_bad += 1
        if i % 500 == 0:
            accepted += sum(1 for it in src.poll() if it.msg is not None)
    tx.sendto(good, ("127.0.0.1", port))
    tx.sendto(good, ("127.0.0.1", port))  # the same signed frame again: a replay
    deadline = time.monotonic() + 2.0
    while time.monotonic() < deadline:
        items = src.poll()
        accepted += sum(1 for it in items if it.msg is not None)
        if src.link.stats.bad_signature + src.link.stats.bad_data >= sent_bad + 1:
            break
        time.sleep(0.01)
    tx.close()
    stats = src.link.stats
    src.close()
    assert accepted == 1  # only the genuine frame, once
    assert stats.bad_signature + stats.bad_data >= sent_bad + 1
    assert stats.bad_signature >= sent_bad
