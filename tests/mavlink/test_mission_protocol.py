"""Mission protocol details: addressing, mission types, clear, set-current, legacy messages,
out-of-sequence items and several ground stations (vehicle and ground-station sides)."""

from __future__ import annotations

import math

import pytest

from tests.mavlink.memory_link import Bus
from tests.mavlink.mission_rig import (
    GCS,
    OLD,
    VEHICLE,
    Rig,
    TwoGroundStations,
    float32,
    mission,
    seqs,
)
from uav_energy.errors import InfeasibleError
from uav_energy.mavlink.dialect import mavlink
from uav_energy.mavlink.mission_client import MissionClient
from uav_energy.mavlink.mission_protocol import item_to_message, message_to_item
from uav_energy.mavlink.mission_server import MissionServer
from uav_energy.missions.items import (
    MAV_CMD_NAV_TAKEOFF,
    MAV_FRAME_GLOBAL_RELATIVE_ALT,
)

# -- addressing, mission types, clear, set current ----------------------------------------


def test_messages_for_another_system_or_component_are_ignored() -> None:
    bus = Bus()
    vehicle1, vehicle2, gcs = bus.attach(1, 1), bus.attach(2, 1), bus.attach(*GCS)
    vehicle1.machine = server1 = MissionServer(vehicle1.send, mission(3))
    vehicle2.machine = MissionServer(vehicle2.send, OLD, system_id=2)
    gcs.machine = client = MissionClient(gcs.send, target_system=2)
    client.start_download(bus.now_s)
    bus.run(lambda: client.done)
    assert client.result == OLD
    assert vehicle1.sent == []
    server1.set_current(1)  # a broadcast, but from a system the client does not follow
    bus.settle(0.1)
    assert client.current_seq is None
    gcs.send(mavlink.MAVLink_mission_request_list_message(1, 5))  # vehicle 1, component 5
    gcs.send(mavlink.MAVLink_mission_clear_all_message(3, 0))
    bus.settle(0.1)
    assert vehicle1.sent_types() == ["MISSION_CURRENT"]
    assert server1.items == mission(3)


def test_broadcast_target_zero_is_answered() -> None:
    rig = Rig(mission(2))
    rig.gcs.send(mavlink.MAVLink_mission_request_list_message(0, 0))
    rig.bus.settle(0.1)
    assert [m.count for m in rig.gcs.received_of("MISSION_COUNT")] == [2]


@pytest.mark.parametrize(
    "mission_type", [mavlink.MAV_MISSION_TYPE_FENCE, mavlink.MAV_MISSION_TYPE_RALLY]
)
def test_fence_and_rally_download_answers_count_zero(mission_type: int) -> None:
    rig = Rig(mission(3))
    rig.download(mission_type=mission_type)
    assert (rig.client.error, rig.client.result) == (None, [])
    (count,) = rig.vehicle.sent
    assert (count.count, count.mission_type) == (0, mission_type)
    rig.gcs.send(mavlink.MAVLink_mission_request_int_message(1, 1, 0, mission_type))
    rig.bus.settle(0.1)
    assert rig.vehicle.sent[-1].type == mavlink.MAV_MISSION_INVALID_SEQUENCE


@pytest.mark.parametrize(
    "mission_type", [mavlink.MAV_MISSION_TYPE_FENCE, mavlink.MAV_MISSION_TYPE_RALLY]
)
def test_fence_and_rally_upload_is_answered_unsupported(mission_type: int) -> None:
    rig = Rig(OLD)
    rig.upload(mission(2), mission_type=mission_type)
    assert rig.client.error == "MAV_MISSION_UNSUPPORTED"
    assert rig.vehicle.sent[-1].mission_type == mission_type
    assert rig.server.items == OLD
    assert rig.server.errors == 1


def test_a_vehicle_refusing_a_complete_upload_keeps_the_old_mission_and_says_invalid() -> None:
    rig = Rig(OLD, refuse=InfeasibleError("cannot fly this"))
    rig.upload(mission(3))
    assert rig.client.error == "MAV_MISSION_INVALID"
    assert rig.server.items == OLD
    assert rig.server.uploads_completed == 0
    rig.client.start_clear(rig.bus.now_s)
    rig.bus.run(lambda: rig.client.done)
    assert rig.client.error == "MAV_MISSION_ERROR"
    assert rig.server.items == OLD


def test_mission_clear_all_clears_acks_and_calls_on_replaced_with_nothing() -> None:
    rig = Rig(OLD)
    rig.client.start_clear(rig.bus.now_s)
    rig.bus.run(lambda: rig.client.done)
    assert rig.client.error is None
    assert rig.server.items == []
    assert [items for _, items in rig.replaced] == [[]]
    rig.client.start_clear(rig.bus.now_s)  # nothing left to clear: ACKed, not notified
    rig.bus.run(lambda: rig.client.done)
    assert rig.client.error is None
    assert len(rig.replaced) == 1


def test_mission_set_current_calls_back_and_broadcasts_mission_current() -> None:
    rig = Rig(mission(3))
    rig.client.set_current(2)
    rig.bus.settle(0.1)
    assert rig.set_current == [2]
    assert (rig.client.current_seq, rig.client.mission_total) == (2, 3)
    rig.download()
    assert [item.current for item in rig.client.result or []] == [0, 0, 1]
    rig.server.item_reached(2)
    rig.bus.settle(0.1)
    assert rig.client.reached_seq == 2


def test_mission_set_current_out_of_range_answers_a_statustext() -> None:
    rig = Rig(mission(3))
    rig.client.set_current(7)
    rig.bus.settle(0.1)
    assert rig.set_current == []
    (text,) = rig.gcs.received_of("STATUSTEXT")
    assert text.severity == mavlink.MAV_SEVERITY_WARNING
    assert "no item 7" in text.text
    assert rig.server.current_seq == 0


# -- legacy messages, out-of-sequence items, several ground stations ----------------------


def test_legacy_mission_request_is_answered_with_mission_item_int() -> None:
    rig = Rig(mission(3))
    rig.gcs.machine = None
    rig.gcs.send(mavlink.MAVLink_mission_request_list_message(1, 1))
    rig.gcs.send(mavlink.MAVLink_mission_request_message(1, 1, 1))
    rig.bus.settle(0.1)
    assert rig.vehicle.sent_types() == ["MISSION_COUNT", "MISSION_ITEM_INT"]
    assert message_to_item(rig.vehicle.sent[1]) == mission(3)[1]


def test_upload_in_legacy_mission_item_is_stored_in_degE7() -> None:
    rig = Rig(OLD)
    rig.gcs.machine = None
    rig.gcs.send(mavlink.MAVLink_mission_count_message(1, 1, 1))
    rig.bus.settle(0.05)
    assert seqs(rig.gcs.received_of("MISSION_REQUEST_INT")) == [0]
    rig.gcs.send(
        mavlink.MAVLink_mission_item_message(
            1, 1, 0, MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_CMD_NAV_TAKEOFF, 0, 1,
            0, 0, 0, 0, -33.7, 151.1, 30.0,
        )
    )  # fmt: skip
    rig.bus.settle(0.05)
    (item,) = rig.server.items
    assert (item.x, item.y) == (round(float32(-33.7) * 1e7), round(float32(151.1) * 1e7))
    assert rig.gcs.received[-1].type == mavlink.MAV_MISSION_ACCEPTED


def test_legacy_mission_item_with_a_nan_longitude_aborts_the_upload_invalid_param6() -> None:
    rig = Rig(OLD)
    rig.gcs.machine = None
    rig.gcs.send(mavlink.MAVLink_mission_count_message(1, 1, 1))
    rig.bus.settle(0.05)
    rig.gcs.send(
        mavlink.MAVLink_mission_item_message(
            1, 1, 0, MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_CMD_NAV_TAKEOFF, 0, 1,
            0, 0, 0, 0, -33.7, math.nan, 30.0,
        )
    )  # fmt: skip
    rig.bus.settle(0.05)
    assert rig.gcs.received[-1].type == mavlink.MAV_MISSION_INVALID_PARAM6_Y
    assert rig.server.items == OLD
    assert rig.server.busy is False


def test_client_downloads_from_a_vehicle_that_answers_in_legacy_mission_item() -> None:
    bus = Bus()
    vehicle, gcs = bus.attach(*VEHICLE), bus.attach(*GCS)
    gcs.machine = client = MissionClient(gcs.send, target_system=1)

    class LegacyVehicle:
        def handle(self, msg, now_s: float) -> None:
            if msg.get_type() == "MISSION_REQUEST_LIST":
                vehicle.send(mavlink.MAVLink_mission_count_message(*GCS, 1))
            elif msg.get_type() == "MISSION_REQUEST_INT":
                vehicle.send(
                    mavlink.MAVLink_mission_item_message(
                        *GCS, 0, MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_CMD_NAV_TAKEOFF, 1, 1,
                        0, 0, 0, 0, 47.5, 8.5, 30.0,
                    )
                )  # fmt: skip

        def tick(self, now_s: float) -> None:
            pass

    vehicle.machine = LegacyVehicle()
    client.start_download(bus.now_s)
    bus.run(lambda: client.done)
    assert client.error is None
    assert [(i.x, i.y, i.z) for i in client.result or []] == [(475000000, 85000000, 30.0)]


def test_an_item_out_of_sequence_is_dropped_and_the_expected_one_requested_again() -> None:
    rig = Rig(OLD)
    rig.gcs.machine = None
    new = mission(2)
    rig.gcs.send(mavlink.MAVLink_mission_count_message(1, 1, 2))
    rig.bus.settle(0.05)
    rig.gcs.send(item_to_message(new[1], 1, 1))
    rig.bus.settle(0.05)
    assert seqs(rig.vehicle.sent) == [0, 0]
    assert rig.server.retries == 0  # a re-request, not a timeout
    rig.gcs.send(item_to_message(new[0], 1, 1))
    rig.gcs.send(item_to_message(new[0], 1, 1))  # a duplicate: dropped without a word
    rig.bus.settle(0.05)
    assert seqs(rig.vehicle.sent) == [0, 0, 1]
    rig.gcs.send(item_to_message(new[1], 1, 1))
    rig.bus.settle(0.05)
    assert rig.server.items == new


def test_out_of_range_download_request_is_answered_invalid_sequence() -> None:
    rig = Rig(mission(3))
    rig.gcs.machine = None
    rig.gcs.send(mavlink.MAVLink_mission_request_int_message(1, 1, 3))
    rig.bus.settle(0.05)
    (answer,) = rig.vehicle.sent
    assert (answer.get_type(), answer.type) == ("MISSION_ACK", mavlink.MAV_MISSION_INVALID_SEQUENCE)
    assert rig.server.errors == 1


def test_the_uploader_may_restart_with_a_new_count() -> None:
    rig = Rig(OLD)
    rig.gcs.machine = None
    new = mission(2)
    rig.gcs.send(mavlink.MAVLink_mission_count_message(1, 1, 3))
    rig.bus.settle(0.05)
    rig.gcs.send(item_to_message(mission(3)[0], 1, 1))
    rig.gcs.send(mavlink.MAVLink_mission_count_message(1, 1, 2))
    rig.bus.settle(0.05)
    assert seqs(rig.vehicle.sent) == [0, 1, 0]
    for item in new:
        rig.gcs.send(item_to_message(item, 1, 1))
        rig.bus.settle(0.05)
    assert rig.server.items == new


def test_an_upload_from_a_second_ground_station_during_an_upload_is_denied() -> None:
    two = TwoGroundStations()
    first, second = two.clients
    new = mission(30, lat_e7=515000000)
    first.start_upload(new, two.bus.now_s)
    two.bus.settle(0.2)
    second.start_upload(mission(2), two.bus.now_s)
    two.bus.run(lambda: first.done and second.done)
    assert second.error == "MAV_MISSION_DENIED"
    assert first.error is None
    assert two.server.items == new


def test_a_download_during_someone_elses_upload_gets_one_whole_mission() -> None:
    old = mission(20, lat_e7=-337000000)
    two = TwoGroundStations(old)
    first, second = two.clients
    new = mission(3, lat_e7=515000000)
    first.start_upload(new, two.bus.now_s)
    second.start_download(two.bus.now_s)
    two.bus.run(lambda: first.done)
    assert not second.done  # the upload completed in the middle of the download
    two.bus.run(lambda: second.done)
    assert first.error is None and second.error is None
    assert two.server.items == new
    assert second.result == old


def test_a_cancelled_upload_leaves_the_old_mission() -> None:
    rig = Rig(OLD)
    rig.client.start_upload(mission(10), rig.bus.now_s)
    rig.bus.settle(0.1)
    rig.client.cancel()
    rig.bus.settle(0.1)
    assert rig.client.error == "cancelled"
    assert rig.server.busy is False
    assert rig.server.items == OLD


def test_unrelated_and_malformed_traffic_is_ignored_without_raising() -> None:
    rig = Rig(mission(2))
    rig.gcs.send(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3))
    rig.vehicle.send(mavlink.MAVLink_heartbeat_message(2, 3, 0, 0, 4, 3))
    rig.vehicle.send(mavlink.MAVLink_mission_count_message(*GCS, 5))  # nobody asked
    rig.vehicle.send(mavlink.MAVLink_mission_ack_message(*GCS, mavlink.MAV_MISSION_ERROR))
    rig.server.handle(mavlink.MAVLink_bad_data(b"\xfd\x00", "junk"), 0.0)
    rig.client.handle(mavlink.MAVLink_bad_data(b"\xfd\x00", "junk"), 0.0)
    rig.bus.settle(0.5)
    assert rig.gcs.sent_types() == ["HEARTBEAT"]
    assert rig.vehicle.sent_types() == ["HEARTBEAT", "MISSION_COUNT", "MISSION_ACK"]
    assert rig.client.done is False and rig.client.error is None
