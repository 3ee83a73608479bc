"""MissionItem <-> MISSION_ITEM_INT / legacy MISSION_ITEM, through pymavlink's wire format."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tests.mavlink.mission_rig import float32, wire
from uav_energy.errors import MissionError
from uav_energy.mavlink.dialect import mavlink
from uav_energy.mavlink.mission_protocol import item_to_message, message_to_item
from uav_energy.missions.items import (
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT,
    MAV_FRAME_LOCAL_NED,
    MAV_FRAME_MISSION,
    MissionItem,
)

exact_floats = st.integers(-4000, 4000).map(lambda i: i / 4)
items_st = st.builds(
    MissionItem,
    seq=st.integers(0, 65535),
    command=st.integers(0, 65535),
    frame=st.integers(0, 21),
    param1=exact_floats,
    param2=exact_floats,
    param3=exact_floats,
    param4=exact_floats,
    x=st.integers(-(2**31), 2**31 - 1),
    y=st.integers(-(2**31), 2**31 - 1),
    z=exact_floats,
    current=st.integers(0, 1),
    autocontinue=st.integers(0, 1),
    mission_type=st.integers(0, 2),
)


@given(items_st)
def test_item_survives_mission_item_int_on_the_wire_unchanged(item: MissionItem) -> None:
    msg = wire(item_to_message(item, 1, 1))
    assert msg.get_type() == "MISSION_ITEM_INT"
    assert (msg.target_system, msg.target_component) == (1, 1)
    assert message_to_item(msg) == item


def test_legacy_mission_item_float_lat_lon_converts_to_degE7() -> None:
    lat_deg, lon_deg = 47.3977419, 8.5455938
    legacy = mavlink.MAVLink_mission_item_message(
        1, 1, 2, MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_CMD_NAV_WAYPOINT, 0, 1,
        0.0, 0.0, 0.0, 0.0, lat_deg, lon_deg, 25.0,
    )  # fmt: skip
    item = message_to_item(wire(legacy))
    # MISSION_ITEM carries float32 degrees (about 0.4 m resolution): why it is deprecated.
    assert item.x == round(float32(lat_deg) * 1e7)
    assert item.y == round(float32(lon_deg) * 1e7)
    assert item.x == pytest.approx(473977419, abs=20)  # float32 step 2**-18 deg
    assert item.y == pytest.approx(85455938, abs=20)
    assert (item.seq, item.frame, item.z) == (2, MAV_FRAME_GLOBAL_RELATIVE_ALT, 25.0)


def test_legacy_mission_item_local_metres_become_metres_x1e4_and_mission_frame_is_as_is() -> None:
    local = mavlink.MAVLink_mission_item_message(
        1, 1, 0, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, 0, 5.0, -2.5, -10.0
    )
    assert (message_to_item(local).x, message_to_item(local).y) == (50000, -25000)
    free = mavlink.MAVLink_mission_item_message(
        1, 1, 0, MAV_FRAME_MISSION, 177, 0, 1, 0, 0, 0, 0, 3.0, 7.0, 0.0
    )
    assert (message_to_item(free).x, message_to_item(free).y) == (3, 7)


@pytest.mark.parametrize("lat", [math.nan, math.inf, 1000.0])
def test_legacy_mission_item_with_an_impossible_position_is_an_input_error(lat: float) -> None:
    legacy = mavlink.MAVLink_mission_item_message(
        1, 1, 4, MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, 0, lat, 8.5, 9
    )
    with pytest.raises(MissionError, match="MISSION_ITEM: item 4, key 'x'"):
        message_to_item(legacy)


def test_message_to_item_rejects_a_message_that_is_not_an_item() -> None:
    with pytest.raises(MissionError, match="got MISSION_COUNT"):
        message_to_item(mavlink.MAVLink_mission_count_message(1, 1, 3))
