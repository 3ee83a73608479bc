"""The vehicle side of the MAVLink mission protocol, as a transport-free state machine.

Implements mavlink.io "Mission Protocol" (https://mavlink.io/en/services/mission.html) for
the flight plan (``mission_type`` 0); geofence and rally plans are not stored: their
download answers MISSION_COUNT 0 and their upload MISSION_ACK MAV_MISSION_UNSUPPORTED.
Timing is the spec's (see :mod:`uav_energy.mavlink.mission_protocol`): during an upload
the server waits 250 ms for each item it requested, re-requests it at most 5 times, and
then aborts with MISSION_ACK MAV_MISSION_OPERATION_CANCELLED.

Cases the spec leaves open, decided here:

- *Atomic upload.* The uploaded items replace the stored mission only when the last one
  arrives ("A new mission should be fully uploaded and accepted before the old mission is
  replaced"); an aborted or cancelled upload leaves the old mission in place. The vehicle
  may still refuse a complete upload: ``on_replaced`` raising a :class:`UavEnergyError`
  (e.g. MissionError, InfeasibleError) keeps the old mission and answers
  MAV_MISSION_INVALID (MAV_MISSION_ERROR for a refused clear) instead of ACCEPTED. A
  MISSION_ITEM whose position cannot be converted aborts the upload with
  MAV_MISSION_INVALID_PARAM5_X / _PARAM6_Y.
- *A second ground station.* While GCS A uploads, a MISSION_COUNT or MISSION_CLEAR_ALL
  from GCS B is answered MAV_MISSION_DENIED ("not accepting any mission commands from this
  communication partner"), as ArduPilot does. A MISSION_COUNT from A itself restarts the
  upload (the same count again is taken as a duplicate and answered by re-sending the
  current request); a MISSION_CLEAR_ALL from A abandons A's upload. Downloads, by anyone,
  are served during an upload and leave it running: they never change the vehicle.
- *Consistent downloads.* MISSION_REQUEST_LIST snapshots the stored mission for that
  peer, and its item requests are served from the snapshot until it acknowledges, asks
  again or uploads, so an upload completing mid-download cannot mix two missions. The
  closing MISSION_ACK is optional (MAVProxy never sends it).
- *Out-of-sequence items.* An item past the expected one is dropped and the expected one
  re-requested at once (spec: "the expected item should be re-requested"); an item before
  it is a duplicate and is dropped silently, since its request is still outstanding.
- *Lost final ACK.* If the last item of the upload just completed arrives again from the
  same peer, the MAV_MISSION_ACCEPTED is sent again (the mission is not replaced twice).
- *Clearing.* MISSION_CLEAR_ALL and MISSION_COUNT 0 clear the mission and ACK it;
  ``on_replaced([])`` is called only if there was something to clear, so a resent clear
  does not notify twice.
- *MISSION_SET_CURRENT* out of range is answered with a STATUSTEXT warning (spec: "On
  failure, the Drone must broadcast a STATUSTEXT").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import ClassVar

from uav_energy.errors import MissionError, UavEnergyError
from uav_energy.mavlink.dialect import mavlink
from uav_energy.mavlink.mission_protocol import (
    ITEM_TIMEOUT_S,
    MAV_MISSION_ACCEPTED,
    MAV_MISSION_DENIED,
    MAV_MISSION_ERROR,
    MAV_MISSION_INVALID,
    MAV_MISSION_INVALID_PARAM5_X,
    MAV_MISSION_INVALID_PARAM6_Y,
    MAV_MISSION_INVALID_SEQUENCE,
    MAV_MISSION_OPERATION_CANCELLED,
    MAV_MISSION_TYPE_ALL,
    MAV_MISSION_TYPE_MISSION,
    MAV_MISSION_UNSUPPORTED,
    MAX_RETRIES,
    Message,
    Peer,
    Send,
    ack,
    addressed_to,
    item_to_message,
    message_to_item,
    mission_type_of,
    request_item,
    sender,
)
from uav_energy.missions.items import MissionItem

_NO_ITEMS: tuple[MissionItem, ...] = ()
_BAD_POSITION = {"x": MAV_MISSION_INVALID_PARAM5_X, "y": MAV_MISSION_INVALID_PARAM6_Y}


@dataclass
class _Upload:
    """An upload in progress: who sends it, how many items, what has arrived."""

    peer: Peer
    count: int
    deadline_s: float
    received: list[MissionItem] = field(default_factory=list)
    retries: int = 0

    @property
    def expected(self) -> int:
        return len(self.received)


class MissionServer:
    """Serves and accepts the vehicle's mission over MAVLink (see the module docstring).

    ``items`` is the mission flown now. ``on_replaced(items)`` is called when an upload
    completes or the mission is cleared, before the ACK and before ``items`` changes; it
    may raise a :class:`UavEnergyError` to refuse the mission. ``on_set_current(seq)`` is
    called when a ground station sets the current item.

    Counters over the server's life: ``requests_served`` (items sent to downloaders),
    ``retries`` (upload items re-requested after a timeout), ``errors`` (error ACKs and
    STATUSTEXT warnings sent, aborted uploads included), ``uploads_completed``.
    """

    def __init__(
        self,
        send: Send,
        items: list[MissionItem],
        *,
        system_id: int = 1,
        component_id: int = 1,
        on_replaced: Callable[[list[MissionItem]], None] | None = None,
        on_set_current: Callable[[int], None] | None = None,
        item_timeout_s: float = ITEM_TIMEOUT_S,
        max_retries: int = MAX_RETRIES,
    ) -> None:
        self._send = send
        self._items: tuple[MissionItem, ...] = tuple(items)
        self.system_id = system_id
        self.component_id = component_id
        self._notify_replaced = on_replaced
        self._notify_set_current = on_set_current
        self.item_timeout_s = item_timeout_s
        self.max_retries = max_retries
        self.current_seq = 0
        self.requests_served = 0
        self.retries = 0
        self.errors = 0
        self.uploads_completed = 0
        self._upload: _Upload | None = None
        self._snapshots: dict[Peer, tuple[MissionItem, ...]] = {}
        self._completed: tuple[Peer, int] | None = None  # (peer, count) of the last upload

    @property
    def items(self) -> list[MissionItem]:
        """The stored (flown) mission."""
        return list(self._items)

    @property
    def busy(self) -> bool:
        """Whether an upload is in progress."""
        return self._upload is not None

    # -- driving -------------------------------------------------------------------------

    def handle(self, msg: Message, now_s: float) -> None:
        """Act on one received message; anything not for this server is ignored."""
        handler = self._HANDLERS.get(msg.get_type())
        if handler is None or not addressed_to(msg, self.system_id, self.component_id):
            return
        handler(self, msg, now_s)

    def tick(self, now_s: float) -> None:
        """Re-request an overdue upload item, or abort the upload once retries run out."""
        upload = self._upload
        if upload is None or now_s < upload.deadline_s:
            return
        if upload.retries < self.max_retries:
            upload.retries += 1
            self.retries += 1
            self._request(upload, now_s)
            return
        self._upload = None
        self._error(upload.peer, MAV_MISSION_OPERATION_CANCELLED, MAV_MISSION_TYPE_MISSION)

    # -- vehicle side: progress announcements ----------------------------------------------

    def set_current(self, seq: int) -> None:
        """The flight engine moved on to item ``seq``: broadcast MISSION_CURRENT."""
        self.current_seq = seq
        self._send(self.current_message())

    def item_reached(self, seq: int) -> None:
        """The flight engine reached item ``seq``: broadcast MISSION_ITEM_REACHED."""
        self._send(mavlink.MAVLink_mission_item_reached_message(seq))

    def current_message(self) -> Message:
        """MISSION_CURRENT for the current item (also for periodic streaming)."""
        state = mavlink.MISSION_STATE_UNKNOWN if self._items else mavlink.MISSION_STATE_NO_MISSION
        return mavlink.MAVLink_mission_current_message(self.current_seq, len(self._items), state)

    # -- download --------------------------------------------------------------------------

    def _on_request_list(self, msg: Message, now_s: float) -> None:
        peer, mission_type = sender(msg), mission_type_of(msg)
        if mission_type != MAV_MISSION_TYPE_MISSION:
            self._send(mavlink.MAVLink_mission_count_message(peer[0], peer[1], 0, mission_type))
            return
        self._snapshots[peer] = self._items
        self._send(
            mavlink.MAVLink_mission_count_message(peer[0], peer[1], len(self._items), mission_type)
        )

    def _on_request(self, msg: Message, now_s: float) -> None:
        """MISSION_REQUEST_INT, or legacy MISSION_REQUEST answered with MISSION_ITEM_INT."""
        peer, mission_type, seq = sender(msg), mission_type_of(msg), int(msg.seq)
        items = (
            self._snapshots.get(peer, self._items)
            if mission_type == MAV_MISSION_TYPE_MISSION
            else _NO_ITEMS
        )
        if not 0 <= seq < len(items):
            self._error(peer, MAV_MISSION_INVALID_SEQUENCE, mission_type)
            return
        item = replace(items[seq], seq=seq, current=int(seq == self.current_seq))
        self._send(item_to_message(item, peer[0], peer[1]))
        self.requests_served += 1

    def _on_ack(self, msg: Message, now_s: float) -> None:
        peer = sender(msg)
        if mission_type_of(msg) != MAV_MISSION_TYPE_MISSION:
            return
        if self._upload is not None and self._upload.peer == peer:
            if msg.type != MAV_MISSION_ACCEPTED:
                self._upload = None  # cancelled by the uploader: keep the old mission
            return
        self._snapshots.pop(peer, None)

    # -- upload ----------------------------------------------------------------------------

    def _on_count(self, msg: Message, now_s: float) -> None:
        peer, mission_type, count = sender(msg), mission_type_of(msg), int(msg.count)
        if mission_type != MAV_MISSION_TYPE_MISSION:
            self._error(peer, MAV_MISSION_UNSUPPORTED, mission_type)
            return
        upload = self._upload
        if upload is not None:
            if upload.peer != peer:
                self._error(peer, MAV_MISSION_DENIED, mission_type)
                return
            if upload.count == count:
                self._request(upload, now_s)  # a resent or duplicated MISSION_COUNT
                return
        self._upload = None
        self._completed = None
        if count == 0:
            self._clear(peer, mission_type)
            return
        self._upload = _Upload(peer, count, now_s)
        self._request(self._upload, now_s)

    def _on_item(self, msg: Message, now_s: float) -> None:
        """MISSION_ITEM_INT, or legacy MISSION_ITEM, during an upload."""
        if mission_type_of(msg) != MAV_MISSION_TYPE_MISSION:
            return
        peer, seq, upload = sender(msg), int(msg.seq), self._upload
        if upload is None or upload.peer != peer:
            if upload is None and self._completed == (peer, seq + 1):
                self._send(ack(peer, MAV_MISSION_ACCEPTED, MAV_MISSION_TYPE_MISSION))
            return
        if seq < upload.expected:
            return  # duplicate: its request is answered already
        if seq > upload.expected:
            self._request(upload, now_s)
            return
        try:
            item = message_to_item(msg)
        except MissionError as exc:
            self._upload = None
            result = _BAD_POSITION.get(exc.key or "", MAV_MISSION_INVALID)
            self._error(peer, result, MAV_MISSION_TYPE_MISSION)
            return
        upload.received.append(replace(item, mission_type=MAV_MISSION_TYPE_MISSION))
        upload.retries = 0
        if upload.expected < upload.count:
            self._request(upload, now_s)
            return
        self._upload = None
        if not self._replace(
            peer, tuple(upload.received), MAV_MISSION_INVALID, MAV_MISSION_TYPE_MISSION
        ):
            return
        self._completed = (peer, upload.count)
        self._snapshots.pop(peer, None)
        self.uploads_completed += 1
        self._send(ack(peer, MAV_MISSION_ACCEPTED, MAV_MISSION_TYPE_MISSION))

    def _replace(
        self, peer: Peer, items: tuple[MissionItem, ...], refusal: int, mission_type: int
    ) -> bool:
        """Make ``items`` the stored mission unless ``on_replaced`` refuses it (then the
        old one stays and ``peer`` gets a MISSION_ACK of ``refusal``)."""
        if self._notify_replaced is not None:
            try:
                self._notify_replaced(list(items))
            except UavEnergyError:
                self._error(peer, refusal, mission_type)
                return False
        self._items = items
        self.current_seq = 0
        return True

    def _request(self, upload: _Upload, now_s: float) -> None:
        upload.deadline_s = now_s + self.item_timeout_s
        self._send(request_item(upload.peer, upload.expected, MAV_MISSION_TYPE_MISSION))

    # -- clear, set current ----------------------------------------------------------------

    def _on_clear_all(self, msg: Message, now_s: float) -> None:
        peer, mission_type = sender(msg), mission_type_of(msg)
        if self._upload is not None:
            if self._upload.peer != peer:
                self._error(peer, MAV_MISSION_DENIED, mission_type)
                return
            self._upload = None
        if mission_type in (MAV_MISSION_TYPE_MISSION, MAV_MISSION_TYPE_ALL):
            self._completed = None
            self._clear(peer, mission_type)
        else:
            self._send(ack(peer, MAV_MISSION_ACCEPTED, mission_type))  # nothing stored

    def _clear(self, peer: Peer, mission_type: int) -> None:
        if self._items and not self._replace(peer, _NO_ITEMS, MAV_MISSION_ERROR, mission_type):
            return
        self.current_seq = 0
        self._send(ack(peer, MAV_MISSION_ACCEPTED, mission_type))

    def _on_set_current(self, msg: Message, now_s: float) -> None:
        seq = int(msg.seq)
        if not 0 <= seq < len(self._items):
            self.errors += 1
            text = f"MISSION_SET_CURRENT: no item {seq} ({len(self._items)} items)"
            self._send(
                mavlink.MAVLink_statustext_message(
                    mavlink.MAV_SEVERITY_WARNING, text.encode("ascii")[:50]
                )
            )
            return
        if self._notify_set_current is not None:
            self._notify_set_current(seq)
        self.set_current(seq)

    def _error(self, peer: Peer, result: int, mission_type: int) -> None:
        self.errors += 1
        self._send(ack(peer, result, mission_type))

    _HANDLERS: ClassVar[dict[str, Callable[[MissionServer, Message, float], None]]] = {
        "MISSION_REQUEST_LIST": _on_request_list,
        "MISSION_REQUEST_INT": _on_request,
        "MISSION_REQUEST": _on_request,
        "MISSION_ACK": _on_ack,
        "MISSION_COUNT": _on_count,
        "MISSION_ITEM_INT": _on_item,
        "MISSION_ITEM": _on_item,
        "MISSION_CLEAR_ALL": _on_clear_all,
        "MISSION_SET_CURRENT": _on_set_current,
    }


__all__ = ["MissionServer"]
