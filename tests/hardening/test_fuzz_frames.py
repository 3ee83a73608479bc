"""100,000 random and mutated MAVLink frames (bit flips, truncation, wrong lengths, wrong CRC,
MAVLink 1 and 2 mixed, unknown ids) through the replay path and the live path: no crash, no
hang, every rejected frame counted, every accepted frame valid, predictions never NaN."""

from __future__ import annotations

import random
import socket
import time

import pytest

from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.mavlink.decode import Decoder
from uav_energy.mavlink.dialect import mavlink
from uav_energy.mavlink.frames import FrameParser
from uav_energy.sources.live import LiveSource

T0 = 1_800_000_000 * 10**9


def base_frames() -> list[bytes]:
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    msgs = [
        mavlink.MAVLink_heartbeat_message(2, 3, 0, 3, 4, 3),
        mavlink.MAVLink_esc_telemetry_1_to_4_message(
            [0] * 4, [1200] * 4, [2400] * 4, [1] * 4, [9131] * 4, [1] * 4
        ),
        mavlink.MAVLink_battery_status_message(
            0, 0, 0, 32767, [4100] * 3 + [65535] * 7, 10000, 100, 10, 90, 0, 0, [0] * 4, 0, 0
        ),
        mavlink.MAVLink_global_position_int_message(
            1000, 453876000, -756960000, 100000, 50000, 100, 0, 0, 0
        ),
        mavlink.MAVLink_local_position_ned_message(1000, 1.0, 2.0, -50.0, 0.0, 0.0, 0.0),
        mavlink.MAVLink_esc_status_message(0, 1, [9131] * 4, [22.0] * 4, [20.0] * 4),
    ]
    frames = [m.pack(mav) for m in msgs]
    frames += [
        m.pack(mav, force_mavlink1=True) for m in msgs if m.get_msgId() < 256
    ]  # v1 ids are 8-bit
    return frames


def mutate(rng: random.Random, frame: bytes) -> bytes:
    b = bytearray(frame)
    kind = rng.randrange(7)
    if kind == 0:  # bit flips
        for _ in range(rng.randint(1, 4)):
            i = rng.randrange(len(b))
            b[i] ^= 1 << rng.randrange(8)
    elif kind == 1:  # truncation
        b = b[: rng.randrange(1, len(b))]
    elif kind == 2:  # wrong length byte
        b[1] = rng.randrange(256)
    elif kind == 3:  # wrong CRC
        b[-1] ^= 0xFF
    elif kind == 4:  # unknown message id (MAVLink 2: 3 bytes at 7..9)
        if b[0] == 0xFD:
            b[7], b[8], b[9] = 0xF0, 0xFF, 0x0F
        else:
            b[5] = 0xFF
    elif kind == 5:  # garbage
        b = bytearray(rng.randbytes(rng.randint(1, 280)))
    else:  # a valid frame, untouched
        pass
    return bytes(b)


def test_100k_mutated_frames_through_the_replay_path():
    rng = random.Random(2026)
    pool = base_frames()
    parser, decoder = FrameParser(), Decoder()
    mon = EnergyMonitor(MonitorConfig())
    accepted = rejected_inputs = 0
    for k in range(100_000):
        frame = mutate(rng, rng.choice(pool))
        before = sum(parser.rejects.values())
        msgs = parser.parse(frame)
        if msgs:
            accepted += 1
        elif sum(parser.rejects.values()) > before:
            rejected_inputs += 1
        for m in msgs:
            assert m.get_msgId() in mavlink.mavlink_map
            for s in decoder.decode(m, T0 + k * 1_000_000):
                e = mon.update(s)
                if e is not None:
                    assert not e.prediction.nan_fields()
    assert accepted + rejected_inputs == 100_000  # every frame either accepted or counted
    assert accepted > 14_000 and rejected_inputs > 60_000


@pytest.mark.parametrize("count", [20_000, pytest.param(100_000, marks=pytest.mark.slow)])
def test_mutated_frames_through_the_live_udp_path(count):
    rng = random.Random(7)
    pool = base_frames()
    src = LiveSource("udpin:127.0.0.1:0", request_mission=False)
    port = src.link.conn.port.getsockname()[1]
    mon = EnergyMonitor(MonitorConfig())
    sent = 0
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
        for k in range(count):
            tx.sendto(mutate(rng, rng.choice(pool)), ("127.0.0.1", port))
            sent += 1
            if k % 200 == 0:
                for item in src.poll():
                    for s in item.samples:
                        mon.update(s)
        # a correctness bound, not a timing one: wait (up to 60 s) until every datagram is
        # accounted for; the background receiver holds them, so waiting loses none
        deadline = time.monotonic() + 60
        st = src.link.stats
        while time.monotonic() < deadline:
            for item in src.poll():
                for s in item.samples:
                    mon.update(s)
            if st.frames_in + st.bad_data >= sent:
                break
            time.sleep(0.01)
    src.close()
    # every datagram became at least one accepted frame or one counted rejection
    assert st.frames_in + st.bad_data >= sent
    assert st.dropped == 0
    if mon.latest is not None:
        assert not mon.latest.nan_fields()
