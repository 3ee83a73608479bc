"""Only mission items (MAV_MISSION_TYPE_MISSION) reach the monitor's route: a geofence or
rally point heard on the link or in a log is not a waypoint to fly."""

from __future__ import annotations

import pytest

from uav_energy.mavlink.decode import Decoder
from uav_energy.mavlink.dialect import mavlink
from uav_energy.samples import MissionItemSample

T_NS = 1_800_000_000 * 10**9


def _item(mission_type: int):
    msg = mavlink.MAVLink_mission_item_int_message(
        255, 190, 1, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 16, 0, 1,
        0, 0, 0, 0, 473977420, 85455940, 20.0, mission_type,
    )  # fmt: skip
    msg.pack(mavlink.MAVLink(None, srcSystem=1, srcComponent=1))
    return msg


def test_a_mission_item_is_decoded():
    (sample,) = Decoder().decode(_item(mavlink.MAV_MISSION_TYPE_MISSION), T_NS)
    assert isinstance(sample, MissionItemSample)
    assert sample.item.seq == 1


@pytest.mark.parametrize(
    "mission_type", [mavlink.MAV_MISSION_TYPE_FENCE, mavlink.MAV_MISSION_TYPE_RALLY]
)
def test_fence_and_rally_items_are_not_waypoints(mission_type):
    assert Decoder().decode(_item(mission_type), T_NS) == []
