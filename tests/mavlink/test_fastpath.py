"""The fast frame decoder is pymavlink, only faster: the same CRC, the same messages from
random payloads of every fixed-layout message type, and, over mutated frames, the same
accepted messages and the same counted rejects as a parser that sends everything through
pymavlink."""

from __future__ import annotations

import random
import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.generator.mavcrc import x25crc

from tests.hardening.test_fuzz_frames import base_frames, mutate
from uav_energy.mavlink import fastpath
from uav_energy.mavlink.dialect import mavlink
from uav_energy.mavlink.frames import FrameParser


@given(st.binary(max_size=300), st.integers(0, 0xFFFF))
def test_crc_x25_equals_pymavlinks_x25crc(data: bytes, init: int) -> None:
    ref = x25crc()
    ref.crc = init
    ref.accumulate(data)
    assert fastpath.crc_x25(data, init) == ref.crc


def frame_of(msg_id: int, payload: bytes, seq: int = 7, sysid: int = 1, compid: int = 1) -> bytes:
    """A MAVLink 2 frame built by hand, its CRC by pymavlink's x25crc (not ours)."""
    cls = mavlink.mavlink_map[msg_id]
    while len(payload) > 1 and payload[-1] == 0:
        payload = payload[:-1]  # MAVLink 2 truncates trailing zeros
    head = struct.pack(
        "<BBBBBBBHB", 0xFD, len(payload), 0, 0, seq, sysid, compid, msg_id & 0xFFFF, msg_id >> 16
    )
    crc = x25crc(bytearray(head[1:] + payload + bytes((cls.crc_extra,)))).crc
    return head + payload + struct.pack("<H", crc)


def same(a: object, b: object) -> bool:
    # repr: NaN fields compare equal to themselves
    return repr(a.to_dict()) == repr(b.to_dict()) and (  # type: ignore[attr-defined]
        a.get_header().__dict__ == b.get_header().__dict__  # type: ignore[attr-defined]
    )


FAST_IDS = sorted(fastpath._LAYOUTS)


def test_most_of_the_dialect_takes_the_fast_path_including_the_high_rate_messages() -> None:
    for name in (
        "ESC_TELEMETRY_1_TO_4",
        "ESC_STATUS",
        "GLOBAL_POSITION_INT",
        "LOCAL_POSITION_NED",
        "ATTITUDE",
        "BATTERY_STATUS",
        "SYS_STATUS",
        "RPM",
        "RAW_RPM",
        "HEARTBEAT",
    ):
        assert getattr(mavlink, f"MAVLINK_MSG_ID_{name}") in fastpath._LAYOUTS, name
    assert len(FAST_IDS) > 0.7 * len(mavlink.mavlink_map)


@settings(max_examples=400, deadline=None)
@given(st.sampled_from(FAST_IDS), st.randoms(use_true_random=False), st.integers(0, 255))
def test_a_random_payload_of_any_fast_type_decodes_as_pymavlink_decodes_it(
    msg_id: int, rnd: random.Random, seq: int
) -> None:
    size = mavlink.mavlink_map[msg_id].unpacker.size
    payload = bytes(rnd.randrange(256) for _ in range(size))
    frame = frame_of(msg_id, payload, seq=seq, sysid=rnd.randrange(1, 255))
    ref = FrameParser(fast=False).parse(frame)
    got = fastpath.decode_frame(frame)
    assert len(ref) == 1 and got is not None
    assert same(ref[0], got)
    assert got.get_srcSystem() == ref[0].get_srcSystem()
    assert got.get_type() == ref[0].get_type()


def test_mutated_frames_give_the_same_messages_and_the_same_counted_rejects() -> None:
    rng = random.Random(20261212)
    frames = base_frames()
    fast, slow = FrameParser(), FrameParser(fast=False)
    taken_fast = 0
    for _ in range(20_000):
        f = mutate(rng, rng.choice(frames)) if rng.random() < 0.8 else rng.choice(frames)
        a, b = fast.parse(f), slow.parse(f)
        assert len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            assert same(x, y)
        taken_fast += fastpath.decode_frame(f) is not None
    assert fast.rejects == slow.rejects
    assert fast.parsed == slow.parsed
    assert taken_fast > 3000  # the fast path did part of the work


def test_frames_it_does_not_take_are_left_to_pymavlink() -> None:
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    hb = mavlink.MAVLink_heartbeat_message(2, 3, 0, 3, 4, 3)
    v2 = hb.pack(mav)
    assert fastpath.decode_frame(v2) is not None
    assert fastpath.decode_frame(hb.pack(mav, force_mavlink1=True)) is None  # MAVLink 1
    assert fastpath.decode_frame(v2 + v2) is None  # two frames in one buffer
    assert fastpath.decode_frame(v2[:-1]) is None  # truncated
    bad = bytearray(v2)
    bad[-1] ^= 0x01
    assert fastpath.decode_frame(bytes(bad)) is None  # bad CRC
    flagged = bytearray(v2)
    flagged[2] = 0x01  # signed: the signature is pymavlink's to check
    assert fastpath.decode_frame(bytes(flagged)) is None
    assert FrameParser(signing_key=b"k" * 32).fast is False


ESC_IDS = [
    mavlink.MAVLINK_MSG_ID_ESC_TELEMETRY_1_TO_4,
    mavlink.MAVLINK_MSG_ID_ESC_TELEMETRY_5_TO_8,
]


@settings(max_examples=300, deadline=None)
@given(
    st.sampled_from(ESC_IDS),
    st.lists(st.sampled_from([0, 1, 9131, 30000, 47000, 65534, 65535]), min_size=12, max_size=12),
    st.integers(1, 254),
    st.integers(1, 14),
)
def test_rotor_frames_decoded_straight_from_the_wire_give_the_samples_and_counts_of_the_message(
    msg_id: int, words: list[int], sysid: int, pole_pairs: int
) -> None:
    """decode_wire (no message object) against FrameParser + Decoder.decode: the same
    samples (NaN sentinels, implausible rpm rejected) and the same decoded/rejected counts.
    Voltage, current and rpm are the fields it reads; 47000 erpm at one pole pair is
    implausible (4922 rad/s is the limit's neighbour), 65535 is unknown."""
    from uav_energy.mavlink.decode import Decoder

    volts, currents, rpm = words[:4], words[4:8], words[8:]
    payload = struct.pack("<4H4H4H4H4H4B", *volts, *currents, *[3] * 4, *rpm, *[1] * 4, *[30] * 4)
    frame = frame_of(msg_id, payload, sysid=sysid)
    wire, ref = Decoder(pole_pairs=pole_pairs), Decoder(pole_pairs=pole_pairs)
    got = wire.decode_wire(frame, 123)
    (msg,) = FrameParser().parse(frame)
    want = ref.decode(msg, 123)
    assert got is not None
    assert repr(got) == repr(want)  # repr: NaN equals NaN
    assert wire.decoded == ref.decoded and wire.rejects == ref.rejects


def test_decode_wire_leaves_other_and_damaged_frames_to_the_message_path() -> None:
    from uav_energy.mavlink.decode import Decoder

    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    esc = mavlink.MAVLink_esc_telemetry_1_to_4_message(
        [0] * 4, [1200] * 4, [2400] * 4, [1] * 4, [9131] * 4, [1] * 4
    ).pack(mav)
    dec = Decoder()
    assert dec.decode_wire(esc, 1) is not None
    assert dec.decode_wire(mavlink.MAVLink_heartbeat_message(2, 3, 0, 3, 4, 3).pack(mav), 1) is None
    bad = bytearray(esc)
    bad[-1] ^= 0x01
    assert dec.decode_wire(bytes(bad), 1) is None  # bad CRC: pymavlink counts the reject
    assert dec.decode_wire(esc[:-1], 1) is None  # truncated
    assert dict(dec.decoded) == {"ESC_TELEMETRY_1_TO_4": 1}


def _samples_of(decoder: object, parser: FrameParser, frame: bytes) -> tuple[list[object], bool]:
    """What a replay makes of one recorded frame (ReplaySource's order): the wire decoder's
    samples, else the message path's; and whether the wire decoder took the frame."""
    direct = decoder.decode_wire(frame, 123)  # type: ignore[attr-defined]
    if direct is not None:
        parser.parsed += 1
        return list(direct), True
    return [s for m in parser.parse(frame) for s in decoder.decode(m, 123)], False  # type: ignore[attr-defined]


@settings(max_examples=400, deadline=None)
@given(st.sampled_from(FAST_IDS), st.randoms(use_true_random=False), st.integers(1, 254))
def test_any_fast_type_straight_from_the_wire_gives_the_samples_and_counts_of_its_message(
    msg_id: int, rnd: random.Random, sysid: int
) -> None:
    """decode_wire takes the positions and every fixed-layout type the monitor does not use
    (no samples); for a random payload of any type, a replay's samples, decoded and
    rejected counts are those of FrameParser + Decoder.decode, whichever path it took.
    Random payloads hold NaN and infinite floats, zero fixes and sentinels."""
    from uav_energy.mavlink.decode import Decoder

    size = mavlink.mavlink_map[msg_id].unpacker.size
    frame = frame_of(msg_id, bytes(rnd.randrange(256) for _ in range(size)), sysid=sysid)
    wire, ref = Decoder(), Decoder()
    fast, slow = FrameParser(), FrameParser(fast=False)
    got, _ = _samples_of(wire, fast, frame)
    want = [s for m in slow.parse(frame) for s in ref.decode(m, 123)]
    assert repr(got) == repr(want)  # repr: NaN equals NaN
    assert wire.decoded == ref.decoded and wire.rejects == ref.rejects
    assert fast.parsed == slow.parsed and fast.rejects == slow.rejects


WIRE_TYPES = [
    "ESC_TELEMETRY_1_TO_4",
    "ESC_TELEMETRY_5_TO_8",
    "GLOBAL_POSITION_INT",
    "LOCAL_POSITION_NED",
    "BATTERY_STATUS",
    "SYS_STATUS",
]


def _compare_paths(msg_id: int, payload: bytes, sysid: int = 1) -> list[object]:
    from uav_energy.mavlink.decode import Decoder

    frame = frame_of(msg_id, payload, sysid=sysid)
    wire, ref = Decoder(), Decoder()
    fast, slow = FrameParser(), FrameParser(fast=False)
    got, took = _samples_of(wire, fast, frame)
    want = [s for m in slow.parse(frame) for s in ref.decode(m, 123)]
    assert took
    assert repr(got) == repr(want)  # repr: NaN equals NaN
    assert wire.decoded == ref.decoded and wire.rejects == ref.rejects
    return got


@pytest.mark.parametrize("name", WIRE_TYPES)
def test_each_wire_type_reads_every_field_from_its_own_place(name: str) -> None:
    """A payload whose every byte differs (so every field has its own value): a wire
    getter that reads one field for another (vx for vy, current for remaining) fails."""
    msg_id = getattr(mavlink, f"MAVLINK_MSG_ID_{name}")
    size = mavlink.mavlink_map[msg_id].unpacker.size
    (sample,) = _compare_paths(msg_id, bytes(range(1, size + 1)))
    values = [v for v in vars(sample).values() if isinstance(v, float) and v == v]
    assert len(values) == len(set(values))  # the fields read are all different


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(WIRE_TYPES), st.randoms(use_true_random=False), st.integers(1, 254))
def test_each_wire_type_on_random_payloads_gives_the_message_paths_samples(
    name: str, rnd: random.Random, sysid: int
) -> None:
    msg_id = getattr(mavlink, f"MAVLINK_MSG_ID_{name}")
    size = mavlink.mavlink_map[msg_id].unpacker.size
    _compare_paths(msg_id, bytes(rnd.randrange(256) for _ in range(size)), sysid)


def test_the_frequent_types_skip_the_message_object_and_the_rest_do_not() -> None:
    from uav_energy.mavlink.decode import Decoder

    dec = Decoder()
    for name in (
        "ESC_TELEMETRY_5_TO_8",
        "GLOBAL_POSITION_INT",
        "LOCAL_POSITION_NED",
        "BATTERY_STATUS",
        "SYS_STATUS",
        "ATTITUDE",
    ):
        size = getattr(mavlink, f"MAVLink_{name.lower()}_message").unpacker.size
        frame = frame_of(getattr(mavlink, f"MAVLINK_MSG_ID_{name}"), bytes(range(1, size + 1)))
        assert dec.decode_wire(frame, 1) is not None, name
    assert dec.decode_wire(frame_of(0, bytes(range(1, 10))), 1) is None  # HEARTBEAT
    assert dec.decode_wire(frame_of(42, bytes(range(1, 7))), 1) is None  # MISSION_CURRENT


def test_mutated_frames_replayed_give_the_samples_and_counts_of_the_message_path() -> None:
    """Damaged, truncated, MAVLink 1 and foreign-id frames of the wire types (and of
    ATTITUDE, which gives no samples) fall back to the message path: over 20,000 of them a
    replay's samples and every count equal those of the message path alone."""
    from uav_energy.mavlink.decode import Decoder

    rng = random.Random(20261213)
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    distinct = [
        mavlink.MAVLink_attitude_message(1000, 0.1, -0.2, 3.0, 0.01, 0.02, 0.03),
        mavlink.MAVLink_sys_status_message(1, 2, 3, 4, 11800, 2345, 67, 5, 6, 7, 8, 9, 10),
        mavlink.MAVLink_global_position_int_message(1, 453876000, -756960000, 2, 3, 4, 5, 6, 7),
        mavlink.MAVLink_local_position_ned_message(1, 1.0, 2.0, -3.0, 4.0, 5.0, 6.0),
    ]  # every velocity and battery field different
    frames = [*base_frames(), *(m.pack(mav) for m in distinct)]
    wire, ref = Decoder(), Decoder()
    fast, slow = FrameParser(), FrameParser(fast=False)
    direct = 0
    for _ in range(20_000):
        f = mutate(rng, rng.choice(frames)) if rng.random() < 0.8 else rng.choice(frames)
        got, took = _samples_of(wire, fast, f)
        direct += took
        assert repr(got) == repr([s for m in slow.parse(f) for s in ref.decode(m, 123)])
    assert direct > 1500  # the wire path did part of the work (2,290 with this seed)
    assert fast.parsed == slow.parsed and fast.rejects == slow.rejects


@settings(max_examples=300, deadline=None)
@given(st.lists(st.integers(0, 65535), min_size=4, max_size=4), st.integers(1, 14))
def test_the_written_out_erpm_conversion_is_the_decoders_speed(rpm: list[int], pole_pairs: int):
    """ESC telemetry speeds skip Decoder._speed for plausible erpm: bit for bit what _speed
    gives (and counts) for any uint16 erpm and pole pair count."""
    from uav_energy.mavlink.decode import NAN, UINT16_MAX, Decoder

    fast, ref = Decoder(pole_pairs=pole_pairs), Decoder(pole_pairs=pole_pairs)
    (s,) = fast._esc_group(1, 1, 0, "ESC_TELEMETRY_1_TO_4", rpm, [0] * 4, [0] * 4)
    want = [
        NAN if r == UINT16_MAX else ref._speed("ESC_TELEMETRY_1_TO_4", float(r), True) for r in rpm
    ]
    assert repr(list(s.speeds_rad_s)) == repr(want)
    assert fast.rejects == ref.rejects
