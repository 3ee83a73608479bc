"""The ground-station side of the MAVLink mission protocol, as a transport-free state machine.

Implements the client operations of mavlink.io "Mission Protocol"
(https://mavlink.io/en/services/mission.html): download (MISSION_REQUEST_LIST, then one
MISSION_REQUEST_INT per item, closed by MISSION_ACK ACCEPTED), upload (MISSION_COUNT, then
the vehicle pulls each item, closed by the vehicle's MISSION_ACK), clear
(MISSION_CLEAR_ALL) and set-current (MISSION_SET_CURRENT, answered by a broadcast
MISSION_CURRENT, with no timeout of its own per the spec). It also follows the target's
MISSION_CURRENT and MISSION_ITEM_REACHED broadcasts, for the live monitor.

Timing is the spec's (see :mod:`uav_energy.mavlink.mission_protocol`): 1.5 s for a
MISSION_COUNT, MISSION_REQUEST_INT or MISSION_ACK, 250 ms for a requested item, each
request resent at most 5 times. After that the operation ends with ``error`` set (e.g.
"timeout waiting for MISSION_COUNT after 5 retries") and a MISSION_ACK
MAV_MISSION_OPERATION_CANCELLED is sent so the vehicle can return to idle at once. An
error ACK from the vehicle ends the operation with its result name as ``error``.

Decisions where the spec is open: an item older than the one expected (a duplicate) is
dropped without a new request, since the outstanding request is still timed; an item
past it is dropped and the expected one re-requested. On an upload timeout the client
resends MISSION_COUNT if the vehicle has not yet asked for anything, otherwise the last
item it sent (a vehicle whose final ACK was lost answers that with the ACK again).
Nothing in ``handle`` or ``tick`` raises for a protocol problem; it is recorded in
``error``.
"""

from __future__ import annotations

from dataclasses import replace

from uav_energy.errors import MissionError, UavEnergyError
from uav_energy.mavlink.dialect import mavlink
from uav_energy.mavlink.mission_protocol import (
    DEFAULT_TIMEOUT_S,
    ITEM_TIMEOUT_S,
    MAV_MISSION_ACCEPTED,
    MAV_MISSION_INVALID,
    MAV_MISSION_INVALID_SEQUENCE,
    MAV_MISSION_OPERATION_CANCELLED,
    MAV_MISSION_TYPE_MISSION,
    MAX_RETRIES,
    Message,
    Send,
    ack,
    addressed_to,
    item_to_message,
    message_to_item,
    mission_type_of,
    request_item,
    result_name,
)
from uav_energy.missions.items import MissionItem

_DOWNLOAD, _UPLOAD, _CLEAR = "download", "upload", "clear"
_INT32_MIN, _INT32_MAX, _UINT16_MAX = -(2**31), 2**31 - 1, 2**16 - 1


class MissionClient:
    """Downloads, uploads and clears one vehicle's mission (see the module docstring).

    One operation runs at a time. While it runs ``busy`` is true; when it ends ``done`` is
    true and either ``error`` is None (success; ``result`` holds the downloaded items for
    a download) or ``error`` says what went wrong. ``retries`` counts every request this
    client resent after a timeout, over its life.
    """

    def __init__(
        self,
        send: Send,
        *,
        target_system: int,
        target_component: int = 1,
        system_id: int = 255,
        component_id: int = 190,
        timeout_s: float = DEFAULT_TIMEOUT_S,
        item_timeout_s: float = ITEM_TIMEOUT_S,
        max_retries: int = MAX_RETRIES,
    ) -> None:
        self._send = send
        self.target = (target_system, target_component)
        self.system_id = system_id
        self.component_id = component_id
        self.timeout_s = timeout_s
        self.item_timeout_s = item_timeout_s
        self.max_retries = max_retries
        self.done = False
        self.result: list[MissionItem] | None = None
        self.error: str | None = None
        self.retries = 0
        self.current_seq: int | None = None
        self.mission_total: int | None = None
        self.reached_seq: int | None = None
        self._op: str | None = None
        self._mission_type = MAV_MISSION_TYPE_MISSION
        self._count = 0
        self._items: list[MissionItem] = []  # received (download) or to send (upload)
        self._last_sent = -1  # upload: highest seq sent
        self._waiting_for = ""
        self._pending: Message = None
        self._deadline_s = 0.0
        self._step_timeout_s = timeout_s
        self._step_retries = 0

    @property
    def busy(self) -> bool:
        """Whether an operation is in progress."""
        return self._op is not None

    # -- operations ------------------------------------------------------------------------

    def start_download(self, now_s: float, *, mission_type: int = MAV_MISSION_TYPE_MISSION) -> None:
        """Ask the vehicle for its mission; ``result`` holds it when ``done``."""
        self._start(_DOWNLOAD, mission_type)
        msg = mavlink.MAVLink_mission_request_list_message(*self.target, mission_type)
        self._expect("MISSION_COUNT", msg, self.timeout_s, now_s)

    def start_upload(
        self,
        items: list[MissionItem],
        now_s: float,
        *,
        mission_type: int = MAV_MISSION_TYPE_MISSION,
    ) -> None:
        """Send ``items`` to the vehicle, in list order (each item's ``seq`` and
        ``mission_type`` are set to its index and ``mission_type``). Raises
        :class:`MissionError` at once for an item MISSION_ITEM_INT cannot carry."""
        for seq, item in enumerate(items):
            for key in ("x", "y"):
                if not _INT32_MIN <= getattr(item, key) <= _INT32_MAX:
                    raise MissionError(
                        "upload", "does not fit MISSION_ITEM_INT's int32", key=key, item=seq
                    )
        if len(items) > _UINT16_MAX:
            raise MissionError(
                "upload", f"{len(items)} items; MISSION_COUNT carries at most {_UINT16_MAX}"
            )
        self._start(_UPLOAD, mission_type)
        self._items = [
            replace(item, seq=seq, mission_type=mission_type) for seq, item in enumerate(items)
        ]
        self._count = len(items)
        msg = mavlink.MAVLink_mission_count_message(*self.target, self._count, mission_type)
        self._expect("MISSION_ACK" if not items else "MISSION_REQUEST", msg, self.timeout_s, now_s)

    def start_clear(self, now_s: float, *, mission_type: int = MAV_MISSION_TYPE_MISSION) -> None:
        """Ask the vehicle to delete its mission (MISSION_CLEAR_ALL)."""
        self._start(_CLEAR, mission_type)
        msg = mavlink.MAVLink_mission_clear_all_message(*self.target, mission_type)
        self._expect("MISSION_ACK", msg, self.timeout_s, now_s)

    def set_current(self, seq: int) -> None:
        """Ask the vehicle to continue at item ``seq``; its MISSION_CURRENT broadcast
        updates ``current_seq`` (the spec gives this no timeout or retry)."""
        self._send(mavlink.MAVLink_mission_set_current_message(*self.target, seq))

    def cancel(self) -> None:
        """Abandon the running operation, telling the vehicle (MAV_MISSION_OPERATION_CANCELLED)."""
        if self._op is not None:
            self._fail("cancelled", MAV_MISSION_OPERATION_CANCELLED)

    # -- driving -------------------------------------------------------------------------

    def handle(self, msg: Message, now_s: float) -> None:
        """Act on one received message; anything not from the target or not for us is ignored."""
        system, component = msg.get_srcSystem(), msg.get_srcComponent()
        if system != self.target[0] or self.target[1] not in (0, component):
            return
        if not addressed_to(msg, self.system_id, self.component_id):
            return
        kind = msg.get_type()
        if kind == "MISSION_CURRENT":
            self.current_seq, self.mission_total = int(msg.seq), int(msg.total)
        elif kind == "MISSION_ITEM_REACHED":
            self.reached_seq = int(msg.seq)
        elif (
            self._op is not None
            and kind in _OPERATION_MESSAGES
            and mission_type_of(msg) == self._mission_type
        ):
            self._on_operation_message(kind, msg, now_s)

    def _on_operation_message(self, kind: str, msg: Message, now_s: float) -> None:
        if kind == "MISSION_ACK":
            self._on_ack(int(msg.type))
        elif self._op == _DOWNLOAD:
            if kind == "MISSION_COUNT":
                self._on_count(int(msg.count), now_s)
            elif kind in ("MISSION_ITEM_INT", "MISSION_ITEM"):
                self._on_item(msg, now_s)
        elif self._op == _UPLOAD and kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            self._on_request(int(msg.seq), now_s)

    def tick(self, now_s: float) -> None:
        """Resend the outstanding request when it is overdue; fail once retries run out."""
        if self._op is None or now_s < self._deadline_s:
            return
        if self._step_retries < self.max_retries:
            self._step_retries += 1
            self.retries += 1
            self._deadline_s = now_s + self._step_timeout_s
            self._send(self._pending)
            return
        self._fail(
            f"timeout waiting for {self._waiting_for} after {self.max_retries} retries",
            MAV_MISSION_OPERATION_CANCELLED,
        )

    # -- download ----------------------------------------------------------------------

    def _on_count(self, count: int, now_s: float) -> None:
        if self._waiting_for != "MISSION_COUNT":
            return  # duplicate
        self._count = count
        if count == 0:
            self._succeed(now_s)
            return
        self._request_next(now_s)

    def _on_item(self, msg: Message, now_s: float) -> None:
        if self._waiting_for == "MISSION_COUNT":
            return
        seq, expected = int(msg.seq), len(self._items)
        if seq < expected:
            return
        if seq > expected:
            self._request_next(now_s)
            return
        try:
            item = message_to_item(msg)
        except MissionError as exc:
            self._fail(str(exc), MAV_MISSION_INVALID)
            return
        self._items.append(item)
        if len(self._items) == self._count:
            self._succeed(now_s)
        else:
            self._request_next(now_s)

    def _request_next(self, now_s: float) -> None:
        seq = len(self._items)
        msg = request_item(self.target, seq, self._mission_type)
        self._expect(f"MISSION_ITEM_INT {seq}", msg, self.item_timeout_s, now_s)

    def _succeed(self, now_s: float) -> None:
        self._send(ack(self.target, MAV_MISSION_ACCEPTED, self._mission_type))
        self._finish(list(self._items), None)

    # -- upload ------------------------------------------------------------------------

    def _on_request(self, seq: int, now_s: float) -> None:
        if not 0 <= seq < self._count:
            self._fail(
                f"vehicle requested item {seq} of a {self._count}-item upload",
                MAV_MISSION_INVALID_SEQUENCE,
            )
            return
        self._last_sent = max(self._last_sent, seq)
        waiting_for = "MISSION_ACK" if self._last_sent == self._count - 1 else "MISSION_REQUEST"
        msg = item_to_message(self._items[seq], *self.target)
        self._expect(waiting_for, msg, self.timeout_s, now_s)

    def _on_ack(self, result: int) -> None:
        if result != MAV_MISSION_ACCEPTED:
            self._finish(None, result_name(result))
        elif self._op == _CLEAR or (self._op == _UPLOAD and self._last_sent == self._count - 1):
            self._finish(None, None)

    # -- state -------------------------------------------------------------------------

    def _start(self, op: str, mission_type: int) -> None:
        if self._op is not None:
            raise UavEnergyError(
                f"mission client for system {self.target[0]} is busy with a {self._op}",
                hint="wait until it is done, or call cancel() first",
            )
        self._op, self._mission_type = op, mission_type
        self.done, self.result, self.error = False, None, None
        self._items, self._count, self._last_sent = [], 0, -1

    def _expect(self, waiting_for: str, msg: Message, timeout_s: float, now_s: float) -> None:
        """Send ``msg`` and wait ``timeout_s`` for ``waiting_for``, resending on timeout."""
        self._waiting_for, self._pending = waiting_for, msg
        self._step_timeout_s, self._deadline_s, self._step_retries = timeout_s, now_s + timeout_s, 0
        self._send(msg)

    def _fail(self, error: str, notify: int) -> None:
        self._send(ack(self.target, notify, self._mission_type))
        self._finish(None, error)

    def _finish(self, result: list[MissionItem] | None, error: str | None) -> None:
        self._op, self._pending = None, None
        self.done, self.result, self.error = True, result, error


_OPERATION_MESSAGES = frozenset(
    {
        "MISSION_ACK",
        "MISSION_COUNT",
        "MISSION_ITEM_INT",
        "MISSION_ITEM",
        "MISSION_REQUEST_INT",
        "MISSION_REQUEST",
    }
)

__all__ = ["MissionClient"]
