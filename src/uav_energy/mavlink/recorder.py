"""Import recording: build a MAVLink 2 message, pack it, decode it again, log both.

:class:`FrameRecorder` is what an importer writes through (:mod:`uav_energy.importers`):
it packs a message as MAVLink 2 (system 1, component 1 unless told otherwise), decodes
the frame again (so the JSON holds the wire's float32 values, as in the simulator's
recordings) and hands frame and message to a log writer. It can also build a message by
name from fields in MAVLink units, and copy a frame as it is (a tlog's).
"""

from __future__ import annotations

import struct
from collections import Counter
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any, Protocol

from uav_energy.errors import InputError
from uav_energy.mavlink.dialect import mavlink
from uav_energy.mavlink.json_codec import dict_to_message


class MavlinkSink(Protocol):
    """What :class:`FrameRecorder` writes to (the project's ``LogWriter``)."""

    def write_mavlink(
        self,
        frame: bytes,
        msg: Any,
        log_time_ns: int,
        *,
        decoded: bool = True,
        publish_time_ns: int | None = None,
    ) -> None: ...


class FrameRecorder:
    """Builds, packs and logs MAVLink 2 messages; counts what it wrote per message type.

    ``log_time_ns`` is also the record's publish time: an import has no wall clock of its
    own. A message whose values do not fit its fields is not written; it is counted in
    :attr:`failed` by type and reason (the importers clamp, so this means a bug or a value
    no clamp anticipated), so that one bad value never ends an import.
    """

    def __init__(self, sink: MavlinkSink, *, system_id: int = 1, component_id: int = 1) -> None:
        self._sink = sink
        self._mav = mavlink.MAVLink(None, srcSystem=system_id, srcComponent=component_id)
        self._parser = mavlink.MAVLink(None)
        self._written: Counter[str] = Counter()
        self._failed: Counter[str] = Counter()

    @property
    def written(self) -> Mapping[str, int]:
        """Messages written so far, per MAVLink message type (``RAW`` = unknown id)."""
        return MappingProxyType(self._written)

    @property
    def failed(self) -> Mapping[str, int]:
        """Messages not written, per ``"TYPE: reason"``."""
        return MappingProxyType(self._failed)

    def emit(self, msgname: str, log_time_ns: int, **fields: Any) -> None:
        """Build ``msgname`` from ``fields`` (MAVLink units; a missing MAVLink 2 extension
        field is zero, ``None`` in a float field is NaN) and log it."""
        msgid = getattr(mavlink, f"MAVLINK_MSG_ID_{msgname}", None)
        if msgid is None:
            raise InputError(f"{msgname} is not a message of the dialect")
        try:
            msg = dict_to_message({"_msgid": msgid, **fields})
        except InputError as exc:
            self._failed[f"{msgname}: {exc}"] += 1
            return
        self.emit_message(msg, log_time_ns)

    def emit_message(self, msg: Any, log_time_ns: int) -> None:
        """Pack a pymavlink message of the dialect as this recorder's system and log it."""
        kind = msg.get_type()
        try:
            frame = bytes(msg.pack(self._mav))
            decoded = self._parser.decode(bytearray(frame))
            self._mav.seq = (self._mav.seq + 1) % 256  # pymavlink counts in send(), not pack()
        except (struct.error, ValueError, OverflowError, TypeError, mavlink.MAVError) as exc:
            self._failed[f"{kind}: a value does not fit its field ({type(exc).__name__})"] += 1
            return
        self._sink.write_mavlink(frame, decoded, log_time_ns, publish_time_ns=log_time_ns)
        self._written[kind] += 1

    def copy(self, frame: bytes, msg: Any | None, log_time_ns: int) -> None:
        """Log a frame as it is (bytes unchanged); ``msg`` None keeps it on the raw topic only."""
        self._sink.write_mavlink(frame, msg, log_time_ns, publish_time_ns=log_time_ns)
        self._written["RAW" if msg is None else msg.get_type()] += 1


__all__ = ["FrameRecorder", "MavlinkSink"]
