"""The MAVLink mission protocol: what both sides share (timing, addressing, item conversion).

The two sides are transport-free state machines, each in its own module:
:class:`~uav_energy.mavlink.mission_server.MissionServer` (the vehicle) and
:class:`~uav_energy.mavlink.mission_client.MissionClient` (the ground station). The caller
feeds each received message to ``handle(msg, now_s)``, calls ``tick(now_s)`` regularly, and
packs and sends whatever the machine hands to its ``send`` callback. Time comes only from
``now_s`` (seconds, monotonic), so a test drives both sides deterministically.

Timing follows the MAVLink Mission Protocol, section "Operation Exceptions > Timeouts and
Retries" (https://mavlink.io/en/services/mission.html#timeout): "Timeout (default): 1500 ms",
"Timeout (mission items): 250 ms", "Retries (max): 5". The item timeout is how long a side
waits for a MISSION_ITEM_INT it requested; the default timeout covers every other reply
(MISSION_COUNT, MISSION_REQUEST_INT, MISSION_ACK). A request is sent once and resent at most
:data:`MAX_RETRIES` times, so a side gives up ``(1 + MAX_RETRIES) * timeout`` after the first
send: 9 s waiting for a MISSION_COUNT or ACK, 1.5 s waiting for an item.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from uav_energy.errors import MissionError
from uav_energy.mavlink.dialect import mavlink
from uav_energy.missions.items import MAV_FRAME_MISSION, MissionItem

DEFAULT_TIMEOUT_S = 1.5
"""mavlink.io Mission Protocol, "Timeout (default): 1500 ms"."""
ITEM_TIMEOUT_S = 0.25
"""mavlink.io Mission Protocol, "Timeout (mission items): 250 ms"."""
MAX_RETRIES = 5
"""mavlink.io Mission Protocol, "Retries (max): 5" (resends after the first send)."""

MAV_MISSION_TYPE_MISSION = mavlink.MAV_MISSION_TYPE_MISSION
MAV_MISSION_TYPE_FENCE = mavlink.MAV_MISSION_TYPE_FENCE
MAV_MISSION_TYPE_RALLY = mavlink.MAV_MISSION_TYPE_RALLY
MAV_MISSION_TYPE_ALL = mavlink.MAV_MISSION_TYPE_ALL

MAV_MISSION_ACCEPTED = mavlink.MAV_MISSION_ACCEPTED
MAV_MISSION_ERROR = mavlink.MAV_MISSION_ERROR
MAV_MISSION_UNSUPPORTED = mavlink.MAV_MISSION_UNSUPPORTED
MAV_MISSION_INVALID = mavlink.MAV_MISSION_INVALID
MAV_MISSION_INVALID_PARAM5_X = mavlink.MAV_MISSION_INVALID_PARAM5_X
MAV_MISSION_INVALID_PARAM6_Y = mavlink.MAV_MISSION_INVALID_PARAM6_Y
MAV_MISSION_INVALID_SEQUENCE = mavlink.MAV_MISSION_INVALID_SEQUENCE
MAV_MISSION_DENIED = mavlink.MAV_MISSION_DENIED
MAV_MISSION_OPERATION_CANCELLED = mavlink.MAV_MISSION_OPERATION_CANCELLED

Message = Any
"""A pymavlink ``MAVLink_message`` (pymavlink ships no type information)."""
Send = Callable[[Message], None]
"""Where a state machine puts each message it emits; the caller packs and sends it."""
Peer = tuple[int, int]
"""(system id, component id) of the other end of a transaction."""

# Frames whose x, y are latitude/longitude (degE7 in MISSION_ITEM_INT, degrees in MISSION_ITEM).
GLOBAL_FRAMES = frozenset(
    {
        mavlink.MAV_FRAME_GLOBAL,
        mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
        mavlink.MAV_FRAME_GLOBAL_INT,
        mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT,
        mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
    }
)
_INT32_MIN, _INT32_MAX = -(2**31), 2**31 - 1


def item_to_message(item: MissionItem, target_system: int, target_component: int) -> Message:
    """The MISSION_ITEM_INT carrying ``item`` to the given system and component."""
    return mavlink.MAVLink_mission_item_int_message(
        target_system,
        target_component,
        item.seq,
        item.frame,
        item.command,
        item.current,
        item.autocontinue,
        item.param1,
        item.param2,
        item.param3,
        item.param4,
        item.x,
        item.y,
        item.z,
        item.mission_type,
    )


def message_to_item(msg: Message) -> MissionItem:
    """The :class:`MissionItem` in a MISSION_ITEM_INT, or in a legacy MISSION_ITEM.

    MISSION_ITEM carries x, y as floats sent as-is (mavlink.io Mission Protocol, "Frames &
    Positional Information"): degrees for global frames, converted here to degE7; metres
    for local frames, converted to metres x 1e4 as MISSION_ITEM_INT encodes them; free
    parameters for MAV_FRAME_MISSION, rounded. Raises :class:`MissionError` for any other
    message, or for a MISSION_ITEM position that is not finite or does not fit an int32
    (its ``key`` is ``"x"`` or ``"y"``).
    """
    kind = msg.get_type()
    if kind == "MISSION_ITEM_INT":
        x, y = int(msg.x), int(msg.y)
    elif kind == "MISSION_ITEM":
        if msg.frame in GLOBAL_FRAMES:
            scale = 1e7
        elif msg.frame == MAV_FRAME_MISSION:
            scale = 1.0
        else:
            scale = 1e4
        x = _scaled_int32(msg.x, scale, "x", msg.seq)
        y = _scaled_int32(msg.y, scale, "y", msg.seq)
    else:
        raise MissionError("MAVLink", f"expected MISSION_ITEM_INT or MISSION_ITEM, got {kind}")
    return MissionItem(
        seq=int(msg.seq),
        command=int(msg.command),
        frame=int(msg.frame),
        param1=float(msg.param1),
        param2=float(msg.param2),
        param3=float(msg.param3),
        param4=float(msg.param4),
        x=x,
        y=y,
        z=float(msg.z),
        current=int(msg.current),
        autocontinue=int(msg.autocontinue),
        mission_type=mission_type_of(msg),
    )


def _scaled_int32(value: float, scale: float, name: str, seq: int) -> int:
    if not math.isfinite(value):
        raise MissionError("MISSION_ITEM", f"{value} is not a position", key=name, item=seq)
    scaled = round(value * scale)
    if not _INT32_MIN <= scaled <= _INT32_MAX:
        raise MissionError(
            "MISSION_ITEM", f"{value} does not fit MISSION_ITEM_INT's int32", key=name, item=seq
        )
    return scaled


def mission_type_of(msg: Message) -> int:
    """The message's ``mission_type`` (a MAVLink 2 extension; 0 = mission when absent)."""
    return int(getattr(msg, "mission_type", MAV_MISSION_TYPE_MISSION))


def result_name(code: int) -> str:
    """The MAV_MISSION_RESULT name of ``code`` (e.g. ``MAV_MISSION_DENIED``)."""
    entry = mavlink.enums["MAV_MISSION_RESULT"].get(code)
    return str(entry.name) if entry is not None else f"MAV_MISSION_RESULT {code}"


def sender(msg: Message) -> Peer:
    """(system id, component id) that sent ``msg``, from its MAVLink header."""
    return (int(msg.get_srcSystem()), int(msg.get_srcComponent()))


def addressed_to(msg: Message, system_id: int, component_id: int) -> bool:
    """Whether ``msg`` targets this system and component (0 is broadcast); messages without
    target fields are broadcasts."""
    target_system = getattr(msg, "target_system", 0)
    target_component = getattr(msg, "target_component", 0)
    return target_system in (0, system_id) and target_component in (0, component_id)


def ack(peer: Peer, result: int, mission_type: int) -> Message:
    """A MISSION_ACK of ``result`` to ``peer``."""
    return mavlink.MAVLink_mission_ack_message(peer[0], peer[1], result, mission_type)


def request_item(peer: Peer, seq: int, mission_type: int) -> Message:
    """A MISSION_REQUEST_INT for item ``seq`` to ``peer``."""
    return mavlink.MAVLink_mission_request_int_message(peer[0], peer[1], seq, mission_type)


__all__ = [
    "DEFAULT_TIMEOUT_S",
    "GLOBAL_FRAMES",
    "ITEM_TIMEOUT_S",
    "MAX_RETRIES",
    "Message",
    "Peer",
    "Send",
    "ack",
    "addressed_to",
    "item_to_message",
    "message_to_item",
    "mission_type_of",
    "request_item",
    "result_name",
    "sender",
]
