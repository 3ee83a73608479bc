"""The synthetic vehicle on the wire: recording, bad input, signing, faults, pacing."""

from __future__ import annotations

import itertools
import math
import os
import random
import socket
import threading
import time

import pytest
from mcap.reader import make_reader

from uav_energy.logfile.reader import LogReader
from uav_energy.logfile.writer import LogWriter
from uav_energy.mavlink.dialect import mavlink
from uav_energy.mavlink.json_codec import message_to_dict
from uav_energy.missions import load_mission
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.sim.faults import FaultConfig
from uav_energy.sim.flight import SimOptions
from uav_energy.sim.vehicle import SyntheticVehicle, VehicleConfig


def _listener() -> tuple[socket.socket, int]:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.settimeout(5.0)
    return s, s.getsockname()[1]


def _sim(port: int, **cfg) -> SyntheticVehicle:
    opts = cfg.pop("options", SimOptions())
    mission = cfg.pop("mission", "paper")
    return SyntheticVehicle(
        PHANTOM2_E300,
        load_mission(mission),
        opts,
        VehicleConfig(connect=f"udpout:127.0.0.1:{port}", start_unix_s=1.8e9, **cfg),
    )


def test_recording_holds_every_channel_with_schemas_and_raw_frames_decode_to_the_json(tmp_path):
    sock, port = _listener()
    path = tmp_path / "rec.mcap"
    sim = _sim(port, speed=0.0, duration_s=40.0)
    with LogWriter(path, source="test") as w:
        sim.writer = w
        sim.run()
    sock.close()
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        for ch in summary.channels.values():
            assert ch.schema_id != 0 and summary.schemas[ch.schema_id].name
        topics = {ch.topic for ch in summary.channels.values()}
    for t in (
        "/mavlink/raw",
        "/mavlink/HEARTBEAT",
        "/mavlink/ESC_TELEMETRY_1_TO_4",
        "/mavlink/BATTERY_STATUS",
        "/mavlink/GLOBAL_POSITION_INT",
        "/mavlink/LOCAL_POSITION_NED",
        "/mavlink/ATTITUDE",
        "/mavlink/MISSION_CURRENT",
        "/mavlink/MISSION_ITEM_REACHED",
        "/mavlink/WIND",
        "/mavlink/SYSTEM_TIME",
        "/mavlink/SYS_STATUS",
        "/truth/state",
    ):
        assert t in topics
    parser = mavlink.MAVLink(None)
    with LogReader(path) as r:
        decoded = [
            message_to_dict(m) for _, fr in r.frames() for m in parser.parse_buffer(fr) or []
        ]
        json_msgs = [d for topic, _, d in r.json_messages() if topic.startswith("/mavlink/")]
        start = r.summary().start_log_time_ns
    assert len(decoded) == len(json_msgs)
    assert sorted(map(repr, decoded)) == sorted(map(repr, json_msgs))
    assert start == pytest.approx(1.8e18, rel=1e-12)  # Unix ns of the sim's start


def test_garbage_on_the_input_port_is_counted_and_ignored_while_sending_goes_on():
    sock, port = _listener()
    sim = _sim(port, speed=5.0, duration_s=6.0)
    done = threading.Event()
    t = threading.Thread(target=lambda: (sim.run(), done.set()), daemon=True)
    t.start()
    _, addr = sock.recvfrom(4096)
    rng = random.Random(3)
    gcs = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    good = mavlink.MAVLink_mission_request_list_message(1, 1, 0).pack(gcs)
    foreign = mavlink.MAVLink_mission_request_list_message(7, 1, 0).pack(gcs)
    bad_crc = bytearray(good)
    bad_crc[-1] ^= 0xFF
    for _ in range(200):
        sock.sendto(os.urandom(rng.randint(1, 300)), addr)
    for _ in range(50):
        sock.sendto(bytes(bad_crc), addr)
        sock.sendto(good[: rng.randint(1, len(good) - 1)], addr)
        sock.sendto(foreign, addr)
        time.sleep(0.001)
    received_after = 0
    deadline = time.monotonic() + 3.0
    while time.monotonic() < deadline and not done.is_set():
        try:
            sock.recvfrom(4096)
            received_after += 1
        except TimeoutError:
            break
    t.join(10)
    sock.close()
    assert received_after > 50  # still sending
    assert sim.link.stats.bad_data >= 50
    assert sim.foreign_target >= 40
    assert sim.engine.t == pytest.approx(6.0, abs=0.2)


def test_signing_key_signs_every_frame():
    sock, port = _listener()
    key = bytes(range(32))
    sim = _sim(port, speed=0.0, duration_s=3.0, signing_key=key)
    sim.run()
    peer = mavlink.MAVLink(None)
    peer.signing.secret_key = key
    peer.signing.link_id = 0
    peer.robust_parsing = True
    n = bad = 0
    sock.settimeout(0.5)
    try:
        while True:
            data, _ = sock.recvfrom(4096)
            for m in peer.parse_buffer(data) or []:
                if m.get_type() == "BAD_DATA":
                    bad += 1
                else:
                    n += 1
                    assert m._signed
    except TimeoutError:
        pass
    sock.close()
    assert n > 50 and bad == 0


def test_faults_are_deterministic_under_a_seed():
    def run(seed: int) -> list[bytes]:
        sock, port = _listener()
        sim = _sim(
            port,
            speed=0.0,
            duration_s=5.0,
            faults=FaultConfig(loss=0.2, duplicate=0.1, reorder=0.1, seed=seed),
        )
        sim.run()
        out = []
        sock.settimeout(0.3)
        try:
            while True:
                out.append(sock.recvfrom(4096)[0])
        except TimeoutError:
            pass
        sock.close()
        return out

    a, b, c = run(1), run(1), run(2)
    assert a == b and a != c
    assert 0.6 * 300 < len(a) < 1.2 * 300  # ~20% lost of ~300 frames, 10% duplicated


def test_speed_10_runs_ten_times_faster_with_consistent_timestamps():
    sock, port = _listener()
    sim = _sim(port, speed=10.0, duration_s=10.0)
    boot_ms: list[int] = []
    unix_us: list[tuple[int, int]] = []
    parser = mavlink.MAVLink(None)
    sock.settimeout(0.5)

    def read() -> None:
        try:
            while True:
                for m in parser.parse_buffer(sock.recvfrom(4096)[0]) or []:
                    if m.get_type() == "ATTITUDE":
                        boot_ms.append(m.time_boot_ms)
                    elif m.get_type() == "SYSTEM_TIME":
                        unix_us.append((m.time_unix_usec, m.time_boot_ms))
        except TimeoutError:
            pass

    reader = threading.Thread(target=read)
    reader.start()
    t0 = time.monotonic()
    sim.run()
    wall = time.monotonic() - t0
    reader.join()
    sock.close()
    # SYSTEM_TIME: Unix time and boot time advance together (sim time, not wall time)
    for us, ms in unix_us:
        assert us - ms * 1000 == pytest.approx(1.8e15, abs=1000)
    assert wall == pytest.approx(1.0, abs=0.35)
    assert boot_ms[-1] == pytest.approx(10_000, abs=150)
    assert all(b2 > b1 for b1, b2 in itertools.pairwise(boot_ms))


def test_the_summary_gives_when_and_with_what_charge_the_mission_completed():
    sock, port = _listener()
    summary = _sim(port, speed=0.0, duration_s=40.0).run()
    sock.close()
    # the paper's one leg (11.72 s) and its 20 s hover, then loitering
    engine_alone = _sim(port, speed=0.0, duration_s=40.0).engine
    engine_alone.advance(40.0)
    done = engine_alone.mission_complete
    assert done is not None and summary.mission_incomplete_reason is None
    assert summary.mission_complete_time_s == pytest.approx(done.time_s, rel=1e-12)
    assert summary.mission_complete_charge_as == pytest.approx(done.charge_as, rel=1e-12)
    assert 31.0 < done.time_s < 32.0 and done.charge_as < summary.consumed_charge_as


@pytest.mark.parametrize(
    ("duration_s", "packs", "reason"),
    [
        (10.0, None, "the run ended at its duration, 10 s, holding at waypoint 1 of 48"),
        (None, 1, "the packs ran dry at"),
    ],
)
def test_a_mission_not_completed_gives_null_figures_and_says_why(duration_s, packs, reason):
    sock, port = _listener()
    sim = _sim(
        port,
        speed=0.0,
        duration_s=duration_s,
        mission="survey",
        options=SimOptions(pack_count=packs),
    )
    summary = sim.run()
    sock.close()
    assert summary.mission_complete_time_s is None
    assert summary.mission_complete_charge_as is None
    assert summary.mission_incomplete_reason is not None
    assert summary.mission_incomplete_reason.startswith(reason)


def test_the_truth_summary_records_when_the_mission_completed(tmp_path):
    sock, port = _listener()
    path = tmp_path / "rec.mcap"
    sim = _sim(port, speed=0.0, duration_s=40.0)
    with LogWriter(path, source="test") as w:
        sim.writer = w
        summary = sim.run()
        sim.write_truth_summary(summary)
    sock.close()
    with LogReader(path) as reader:
        (*_, (_, _, last)) = reader.json_messages("/truth/summary")
    assert summary.mission_complete_time_s is not None
    assert last["mission_complete_time_s"] == summary.mission_complete_time_s
    assert last["mission_complete_charge_as"] == summary.mission_complete_charge_as
    assert last["mission_incomplete_reason"] is None


EVERY_ITEM = "\n".join(
    [
        "QGC WPL 110",
        "0\t1\t0\t16\t0\t0\t0\t0\t45.0\t-75.0\t100\t1",
        "1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t25\t1",
        "2\t0\t3\t178\t1\t8\t-1\t0\t0\t0\t0\t1",
        "3\t0\t3\t16\t4\t0\t0\t0\t45.0009\t-75.0\t25\t1",
        "4\t0\t3\t18\t1\t0\t12\t0\t45.0\t-74.9987\t30\t1",
        "5\t0\t2\t177\t3\t1\t0\t0\t0\t0\t0\t1",
        "6\t0\t2\t20\t0\t0\t0\t0\t0\t0\t0\t1",
    ]
)


@pytest.mark.parametrize("own_items", [True, False])
def test_a_ground_station_following_mission_current_is_on_the_waypoint_flown(tmp_path, own_items):
    """What the vehicle serves and how MISSION_CURRENT numbers it agree: a station that
    downloads the mission and reads it (the monitor's route tracker) is on the engine's
    waypoint at every change of target, through the jump's second lap. With its own items
    the vehicle serves the file as written (DO_JUMP and DO_CHANGE_SPEED kept, 7 items);
    without, one waypoint item each (it numbered them 1..N but named the file's seqs)."""
    from uav_energy.estimator.route import RouteTracker
    from uav_energy.missions.builtin import load_mission_source

    path = tmp_path / "every.waypoints"
    path.write_text(EVERY_ITEM + "\n", encoding="utf-8")
    source = load_mission_source(path)
    sock, port = _listener()
    sim = SyntheticVehicle(
        PHANTOM2_E300,
        source.mission,
        SimOptions(),
        VehicleConfig(connect=f"udpout:127.0.0.1:{port}", start_unix_s=1.8e9),
        items=source.items if own_items else None,
    )
    sock.close()
    served = sim.server.items
    assert len(served) == (7 if own_items else len(source.mission.waypoints) + 1)
    tracker = RouteTracker(None)
    tracker.set_items(served)
    assert tracker.mission is not None
    flown = source.mission.waypoints
    assert [w.seq for w in flown] == [1, 3, 4, 3, 4, 6, 6]  # takeoff, lap, lap, RTL (2 legs)
    assert len(tracker.mission.waypoints) == len(flown)
    changes = 0
    while sim.engine.mission_complete is None:
        sim.engine.advance(1.0)
        for ev in sim.engine.pop_events():
            if ev.kind == "current":
                tracker.progress(sim.encoder.item_seq(ev.index), None, 0)
                at = tracker.target_index
                if at != ev.index:  # an RTL's two legs share its seq: the first of them
                    assert own_items and at == ev.index - 1
                    assert flown[at].seq == flown[ev.index].seq
                theirs = tracker.mission.waypoints[at].position_m
                assert math.dist(theirs, flown[at].position_m) < 0.01  # degE7 in the items
                changes += 1
    assert changes == len(flown)
    assert sim.encoder.mission_current(sim.engine.sample()).total == len(served)
