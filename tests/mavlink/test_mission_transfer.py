"""Mission download and upload, MissionClient against MissionServer, over clean and bad links.

Every transfer runs over :mod:`tests.mavlink.memory_link` (packed with the sender's
pymavlink object, parsed by the receiver's) on a simulated clock, so the spec's timeouts
are checked in simulated seconds.
"""

from __future__ import annotations

from dataclasses import replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.mavlink.memory_link import Endpoint
from tests.mavlink.mission_rig import OLD, Rig, mission, seqs
from uav_energy.errors import UavEnergyError
from uav_energy.mavlink.dialect import mavlink
from uav_energy.mavlink.mission_protocol import DEFAULT_TIMEOUT_S, ITEM_TIMEOUT_S, MAX_RETRIES
from uav_energy.missions.items import MissionItem

# -- download and upload over a clean link -------------------------------------------------


@pytest.mark.parametrize("n", [0, 1, 3, 200])
def test_download_returns_the_vehicles_mission(n: int) -> None:
    rig = Rig(mission(n))
    rig.download()
    assert rig.client.error is None
    assert rig.client.result == mission(n)
    assert rig.client.retries == 0
    assert rig.server.requests_served == n


def test_download_follows_the_spec_message_sequence() -> None:
    rig = Rig(mission(3))
    rig.download()
    assert rig.gcs.sent_types() == ["MISSION_REQUEST_LIST"] + ["MISSION_REQUEST_INT"] * 3 + [
        "MISSION_ACK"
    ]
    assert seqs(rig.gcs.sent[1:4]) == [0, 1, 2]
    assert rig.gcs.sent[-1].type == mavlink.MAV_MISSION_ACCEPTED
    assert rig.vehicle.sent_types() == ["MISSION_COUNT"] + ["MISSION_ITEM_INT"] * 3
    assert rig.vehicle.sent[0].count == 3


@pytest.mark.parametrize("n", [0, 1, 3, 200])
def test_upload_replaces_the_mission_and_calls_on_replaced_once_at_completion(n: int) -> None:
    rig = Rig(OLD)
    new = mission(n, lat_e7=515000000)
    stored_during: list[list[MissionItem]] = []

    def watch() -> None:
        if not rig.client.done:
            stored_during.append(rig.server.items)

    rig.client.start_upload(new, rig.bus.now_s)
    rig.bus.run(lambda: rig.client.done, on_step=watch)
    assert rig.client.error is None
    assert rig.server.items == new
    assert [items for _, items in rig.replaced] == [new]
    # the old mission is flown until the step in which the last item arrives
    assert all(items == OLD for items in stored_during[:-1])
    assert len(rig.vehicle.received_of("MISSION_ITEM_INT")) == n
    assert rig.server.busy is False


def test_upload_follows_the_spec_message_sequence() -> None:
    rig = Rig()
    rig.upload(mission(3))
    assert rig.gcs.sent_types() == ["MISSION_COUNT"] + ["MISSION_ITEM_INT"] * 3
    assert rig.vehicle.sent_types() == ["MISSION_REQUEST_INT"] * 3 + ["MISSION_ACK"]
    assert seqs(rig.vehicle.sent[:3]) == [0, 1, 2]
    assert rig.vehicle.sent[-1].type == mavlink.MAV_MISSION_ACCEPTED


def test_upload_renumbers_items_in_list_order() -> None:
    rig = Rig()
    shuffled = [replace(item, seq=9 - item.seq) for item in mission(3)]
    rig.upload(shuffled)
    assert [item.seq for item in rig.server.items] == [0, 1, 2]


def test_client_refuses_a_second_operation_while_busy() -> None:
    rig = Rig()
    rig.client.start_download(0.0)
    with pytest.raises(UavEnergyError, match="busy with a download"):
        rig.client.start_upload(mission(2), 0.0)


# -- loss, duplication, reordering ---------------------------------------------------------


@pytest.mark.parametrize("seed", range(5))
def test_transfers_complete_through_30_percent_loss_both_ways(seed: int) -> None:
    """30% loss each way: a request and its answer both arrive with p = 0.49, so with the
    spec's 5 retries a step gives up with p = 0.51**6 = 1.8% (a 20-item transfer fails one
    time in four). Completion is shown with 10 retries (0.06% a step); the spec's own
    numbers are held to the no-corruption property below."""
    rig = Rig(OLD, max_retries=10, seed=seed, loss=0.3)
    new = mission(20, lat_e7=515000000)
    rig.upload(new)
    assert rig.client.error is None
    assert rig.server.items == new
    assert rig.server.retries > 0
    rig.download()
    assert rig.client.error is None
    assert rig.client.result == new
    assert rig.client.retries > 0
    assert rig.bus.frames_lost > 0


def test_total_loss_ends_a_download_with_a_timeout_after_the_spec_retries_and_time() -> None:
    rig = Rig(loss=1.0)
    took_s = rig.download()
    assert rig.client.error == "timeout waiting for MISSION_COUNT after 5 retries"
    assert rig.client.result is None
    assert rig.client.retries == MAX_RETRIES
    assert rig.gcs.sent_types().count("MISSION_REQUEST_LIST") == 1 + MAX_RETRIES
    assert (1 + MAX_RETRIES) * DEFAULT_TIMEOUT_S <= took_s <= 9.0 + rig.bus.step_s
    assert rig.gcs.sent[-1].type == mavlink.MAV_MISSION_OPERATION_CANCELLED


def test_total_loss_ends_an_upload_with_a_timeout_after_the_spec_retries_and_time() -> None:
    rig = Rig(loss=1.0)
    took_s = rig.upload(mission(3))
    assert rig.client.error == "timeout waiting for MISSION_REQUEST after 5 retries"
    assert rig.gcs.sent_types().count("MISSION_COUNT") == 1 + MAX_RETRIES
    assert took_s <= (1 + MAX_RETRIES) * DEFAULT_TIMEOUT_S + rig.bus.step_s
    assert rig.server.items == OLD


def test_vehicle_aborts_a_stalled_upload_after_the_spec_retries_and_keeps_the_old_mission() -> None:
    rig = Rig(OLD)
    rig.bus.drop = lambda source, dest, msg: msg.get_type() == "MISSION_ITEM_INT" and msg.seq >= 3
    first_request_s: list[float] = []
    abort_s: list[float] = []

    def watch() -> None:
        requests = [m for m in rig.vehicle.sent if m.get_type() == "MISSION_REQUEST_INT"]
        if not first_request_s and requests and requests[-1].seq == 3:
            first_request_s.append(rig.bus.now_s)
        if first_request_s and not abort_s and not rig.server.busy:
            abort_s.append(rig.bus.now_s)

    rig.client.start_upload(mission(10), rig.bus.now_s)
    rig.bus.run(lambda: rig.client.done, on_step=watch)
    assert rig.server.items == OLD
    assert rig.replaced == []
    assert rig.server.busy is False
    assert rig.server.retries == MAX_RETRIES
    requests = [m for m in rig.vehicle.sent if m.get_type() == "MISSION_REQUEST_INT"]
    assert seqs(requests) == [0, 1, 2] + [3] * (1 + MAX_RETRIES)
    abort = rig.vehicle.sent[-1]
    assert (abort.get_type(), abort.type) == (
        "MISSION_ACK",
        mavlink.MAV_MISSION_OPERATION_CANCELLED,
    )
    assert rig.client.error == "MAV_MISSION_OPERATION_CANCELLED"
    # (1 + 5) item timeouts of 250 ms, each rounded up to the next 20 ms step at most
    took_s = abort_s[0] - first_request_s[0]
    spec_s = (1 + MAX_RETRIES) * ITEM_TIMEOUT_S
    assert spec_s <= took_s <= spec_s + (1 + MAX_RETRIES) * rig.bus.step_s


def test_a_lost_final_ack_is_sent_again_when_the_last_item_repeats() -> None:
    rig = Rig(OLD)
    acks_dropped: list[object] = []

    def drop_first_ack(source: Endpoint, dest: Endpoint, msg) -> bool:
        if msg.get_type() == "MISSION_ACK" and not acks_dropped:
            acks_dropped.append(msg)
            return True
        return False

    rig.bus.drop = drop_first_ack
    new = mission(3, lat_e7=515000000)
    rig.upload(new)
    assert rig.client.error is None
    assert [items for _, items in rig.replaced] == [new]
    assert rig.vehicle.sent_types().count("MISSION_ACK") == 2
    assert rig.client.retries == 1


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(0, 25),
    loss=st.sampled_from([0.0, 0.1, 0.3, 0.5]),
    duplicate=st.floats(0.0, 0.5),
    reorder=st.floats(0.0, 0.5),
)
def test_loss_duplication_and_reordering_never_corrupt_a_mission(
    seed: int, n: int, loss: float, duplicate: float, reorder: float
) -> None:
    """With the spec's timing: a transfer either completes with exactly the items sent, or
    fails and leaves the vehicle's mission whole; without loss it always completes."""
    rig = Rig(OLD, seed=seed, loss=loss, duplicate=duplicate, reorder=reorder)
    new = mission(n, lat_e7=515000000)
    rig.upload(new)
    rig.bus.settle(2.0)  # late duplicates must not undo or redo anything
    uploaded = rig.client.error is None
    replaced = rig.server.items == new
    # the vehicle holds one whole mission; the client may miss the last ACK of a success
    assert replaced or rig.server.items == OLD
    assert replaced or not uploaded
    assert [items for _, items in rig.replaced] == ([new] if replaced else [])
    rig.download()
    if rig.client.error is None:
        assert rig.client.result == rig.server.items
    if loss == 0.0:
        assert uploaded
        assert rig.client.error is None


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(0, 25),
    duplicate=st.floats(0.0, 0.5),
    reorder=st.floats(0.0, 0.5),
)
def test_duplication_and_reordering_alone_never_stop_back_to_back_transfers(
    seed: int, n: int, duplicate: float, reorder: float
) -> None:
    """Late copies of one operation's messages must not spoil the next one."""
    rig = Rig(OLD, seed=seed, duplicate=duplicate, reorder=reorder)
    new = mission(n, lat_e7=515000000)
    rig.upload(new)
    assert rig.client.error is None
    rig.download()
    assert (rig.client.error, rig.client.result) == (None, new)
    rig.upload(OLD)
    assert rig.client.error is None
    assert rig.server.items == OLD


def test_an_item_mission_item_int_cannot_carry_is_refused_before_anything_is_sent() -> None:
    rig = Rig()
    with pytest.raises(UavEnergyError, match="item 1, key 'y'"):
        rig.upload([OLD[0], replace(OLD[1], y=2**31)])
    assert rig.gcs.sent == []
    assert rig.client.busy is False
