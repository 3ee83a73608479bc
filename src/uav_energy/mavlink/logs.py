"""MAVLink for log import: read telemetry logs and DataFlash logs, build and record frames.

pymavlink lives in this package only, so the importers (:mod:`uav_energy.importers`) get
everything pymavlink-shaped from here:

- :func:`read_tlog` walks a MAVLink telemetry log (QGroundControl / MAVProxy ``.tlog``:
  each record is an 8-byte big-endian timestamp, microseconds since the Unix epoch,
  followed by one MAVLink 1 or 2 frame). It yields each frame with its bytes exactly as
  stored, decoded by the project's dialect, and every stretch it could not use (a frame
  failing its CRC, bytes between records, a record cut short) with its byte offset.
- :class:`DataFlashLog` reads an ArduPilot DataFlash ``.bin`` with pymavlink's
  ``DFReader_binary``, in file order, and reports bytes the reader had to skip.
- :class:`FrameRecorder` builds a message by name from fields in MAVLink units, packs it
  as MAVLink 2 (system 1, component 1 unless told otherwise), decodes the frame again
  (so the JSON holds the wire's float32 values, as in the simulator's recordings) and
  hands frame and message to a log writer.

pymavlink's warts are kept in here: DFReader prints to stdout and stderr (silenced while
it reads a record: ``sys.stdout``/``sys.stderr`` point elsewhere for that moment, process
wide), its index and clock scan the whole file before the first record and stop at the
first unknown message type (not used: records are read one after the other and the
importer works out the time base itself), and decoding raises bare ``MAVError``. The tlog
is split into records here rather than by ``mavutil.mavlogfile``, which reads through the
module-global dialect byte by byte and does not say where a frame started or what it
skipped; pymavlink's ``MAVLink.decode`` checks each frame's length and CRC.
"""

from __future__ import annotations

import contextlib
import io
import math
import mmap
import os
import struct
import sys
from collections import Counter
from collections.abc import Callable, Collection, Iterator, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Protocol

from pymavlink import DFReader

from uav_energy.errors import InputError
from uav_energy.mavlink.dialect import mavlink
from uav_energy.mavlink.json_codec import dict_to_message

TLOG_TIMESTAMP_BYTES = 8
_V1, _V2 = 0xFE, 0xFD
_SIGNATURE_BYTES = 13
# A timestamp that can start a record when re-synchronising: 2000-01-01 .. 2100-01-01 (us).
_PLAUSIBLE_US = (946_684_800_000_000, 4_102_444_800_000_000)
_RESYNC_WINDOW_US = 24 * 3600 * 1_000_000
UINT16_MAX = 65535


# --- units -------------------------------------------------------------------------------


def clamp_int(value: float, lo: int, hi: int, *, unknown: int | None = None) -> int:
    """``value`` rounded into [lo, hi]; NaN becomes ``unknown`` (or ``lo`` if none given)."""
    x = float(value)
    if math.isnan(x):
        return lo if unknown is None else unknown
    if math.isinf(x):
        return hi if x > 0 else lo
    return max(lo, min(hi, round(x)))


def deg_e7(deg: float) -> int:
    """Degrees as MAVLink's int32 degE7 (NaN -> 0, MAVLink's "unknown" position)."""
    return clamp_int(float(deg) * 1e7, -(2**31), 2**31 - 1, unknown=0)


def battery_cells_mv(volts: float) -> list[int]:
    """BATTERY_STATUS ``voltages`` for a pack voltage without cell voltages: the pack in
    cell 0, the others UINT16_MAX (unused); above 65.534 V cell 0 is 65534 and cell 1 the
    remainder (common.xml, BATTERY_STATUS.voltages). NaN: all UINT16_MAX."""
    cells = [UINT16_MAX] * 10
    if math.isnan(float(volts)):
        return cells
    mv = clamp_int(float(volts) * 1000.0, 0, 2 * (UINT16_MAX - 1))
    cells[0] = min(mv, UINT16_MAX - 1)
    if mv > UINT16_MAX - 1:
        cells[1] = mv - (UINT16_MAX - 1)
    return cells


def heading_cdeg(deg: float) -> int:
    """A heading as MAVLink's cdeg in [0, 35999]; UINT16_MAX when unknown (NaN)."""
    d = float(deg)
    return UINT16_MAX if not math.isfinite(d) else clamp_int((d % 360.0) * 100.0, 0, 35999)


def mav_enum(name: str) -> int:
    """The value of a MAVLink enum entry of the dialect, e.g. ``MAV_TYPE_QUADROTOR``."""
    value = getattr(mavlink, name, None)
    if not isinstance(value, int):
        raise InputError(f"{name} is not a MAVLink enum entry of the dialect")
    return value


# --- recording ---------------------------------------------------------------------------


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


# --- telemetry logs (.tlog) ----------------------------------------------------------------


@dataclass(frozen=True)
class TlogFrame:
    """One record of a tlog: ``frame`` is the stored bytes; ``message`` None when the
    dialect does not know the message id (the frame cannot be checked or decoded)."""

    offset: int
    time_unix_us: int
    frame: bytes
    message: Any | None


@dataclass(frozen=True)
class TlogDamage:
    """Bytes of a tlog that gave no frame. ``kind``: ``"crc"`` (a whole record whose frame
    fails its checksum), ``"garbage"`` (bytes between records), ``"truncated"`` (the file
    ends inside a record)."""

    offset: int
    length_bytes: int
    kind: str
    reason: str


def read_tlog(path: str | os.PathLike[str]) -> Iterator[TlogFrame | TlogDamage]:
    """The records of a tlog in file order, and what lies between them (see the module)."""
    with open(path, "rb") as f:
        size = os.fstat(f.fileno()).st_size
        if size == 0:
            return
        with mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as mm:
            yield from _TlogWalk(mm, size).records()


class _TlogWalk:
    def __init__(self, data: bytes | mmap.mmap, size: int) -> None:
        self.data = data
        self.size = size
        self.parser = mavlink.MAVLink(None)
        self.last_us: int | None = None

    def frame_length(self, at: int) -> int | None:
        """Length of the frame starting at ``at`` from its header, None if the header is cut."""
        d = self.data
        if d[at] == _V1:
            return None if at + 2 > self.size else 6 + d[at + 1] + 2
        if at + 3 > self.size:
            return None
        signed = d[at + 2] & 0x01
        return 10 + d[at + 1] + 2 + (_SIGNATURE_BYTES if signed else 0)

    def decode(self, frame: bytes) -> tuple[Any | None, str | None]:
        """(message or None for an unknown id, None) or (None, why it failed)."""
        try:
            msg = self.parser.decode(bytearray(frame))
        except Exception as exc:  # pymavlink raises MAVError, struct.error, ...
            return None, " ".join(str(exc).split())[:120] or type(exc).__name__
        if msg.get_type() == "UNKNOWN" or isinstance(msg, mavlink.MAVLink_unknown):
            return None, None
        return msg, None

    def record_at(self, p: int, *, strict: bool) -> tuple[int, Any | None] | None:
        """(end, message) if a checked record starts at ``p``. ``strict`` (re-synchronising)
        also wants a plausible timestamp and a decodable message of a known type."""
        d = self.data
        if p + TLOG_TIMESTAMP_BYTES >= self.size or d[p + 8] not in (_V1, _V2):
            return None
        flen = self.frame_length(p + 8)
        if flen is None or p + 8 + flen > self.size:
            return None
        t_us = int.from_bytes(d[p : p + 8], "big")
        if strict:
            lo, hi = _PLAUSIBLE_US
            if self.last_us is not None:
                lo, hi = self.last_us - _RESYNC_WINDOW_US, self.last_us + _RESYNC_WINDOW_US
            if not lo <= t_us <= hi:
                return None
        msg, problem = self.decode(bytes(d[p + 8 : p + 8 + flen]))
        if problem is not None or (strict and msg is None):
            return None
        return p + 8 + flen, msg

    def plausible_unknown(self, t_us: int, end: int) -> bool:
        """A frame of an unknown message id cannot be checked by its CRC: take it for a
        record only if its timestamp is plausible and the next record starts where it ends."""
        lo, hi = _PLAUSIBLE_US
        if self.last_us is not None:
            lo, hi = self.last_us - _RESYNC_WINDOW_US, self.last_us + _RESYNC_WINDOW_US
        if not lo <= t_us <= hi:
            return False
        return end == self.size or (end + 8 < self.size and self.data[end + 8] in (_V1, _V2))

    def resync(self, start: int) -> int | None:
        """The first offset >= ``start`` where a checked record starts, or None."""
        d, size = self.data, self.size
        magic_v1, magic_v2 = bytes([_V1]), bytes([_V2])
        next_v1, next_v2 = d.find(magic_v1, start + 8), d.find(magic_v2, start + 8)
        while next_v1 >= 0 or next_v2 >= 0:
            q = min(i for i in (next_v1, next_v2) if i >= 0)
            if self.record_at(q - 8, strict=True) is not None:
                return q - 8
            if q == next_v1:
                next_v1 = d.find(magic_v1, q + 1) if q + 1 < size else -1
            else:
                next_v2 = d.find(magic_v2, q + 1) if q + 1 < size else -1
        return None

    def records(self) -> Iterator[TlogFrame | TlogDamage]:
        d, size, p = self.data, self.size, 0
        while p < size:
            flen = self.frame_length(p + 8) if p + 8 < size and d[p + 8] in (_V1, _V2) else None
            if flen is None or p + 8 + flen > size:
                q = self.resync(p + 1)
                if q is None:
                    yield self._tail(p, flen)
                    return
                yield TlogDamage(p, q - p, "garbage", "bytes between records that are no record")
                p = q
                continue
            end = p + 8 + flen
            frame = bytes(d[p + 8 : end])
            msg, problem = self.decode(frame)
            if problem is not None:
                if end == size or self.record_at(end, strict=False) is not None:
                    yield TlogDamage(p, end - p, "crc", f"the frame does not decode: {problem}")
                    p = end
                    continue
                q = self.resync(p + 1)
                if q is None:
                    yield TlogDamage(
                        p, size - p, "garbage", f"no record decodes from here on ({problem})"
                    )
                    return
                yield TlogDamage(p, q - p, "garbage", f"bytes between records ({problem})")
                p = q
                continue
            t_us = int.from_bytes(d[p : p + 8], "big")
            if msg is None and not self.plausible_unknown(t_us, end):
                q = self.resync(p + 1)
                stop = size if q is None else q
                yield TlogDamage(p, stop - p, "garbage", "bytes that are no record")
                if q is None:
                    return
                p = q
                continue
            self.last_us = t_us
            yield TlogFrame(p, t_us, frame, msg)
            p = end

    def _tail(self, p: int, flen: int | None) -> TlogDamage:
        n = self.size - p
        if p + 8 >= self.size:
            return TlogDamage(
                p, n, "truncated", f"the file ends inside a record's timestamp ({n} of 8+ bytes)"
            )
        if self.data[p + 8] not in (_V1, _V2):
            return TlogDamage(p, n, "garbage", "the last bytes are no record")
        want = "?" if flen is None else str(8 + flen)
        return TlogDamage(
            p, n, "truncated", f"the file ends inside the last record ({n} of {want} bytes)"
        )


# --- DataFlash logs (.bin) ---------------------------------------------------------------


@dataclass(frozen=True)
class DataFlashRecord:
    """One DataFlash message: its type name (``BAT``, ``GPS``, ...) and its columns with
    DFReader's multipliers applied (so ``Lat`` is degrees, ``TimeUS`` microseconds)."""

    offset: int
    name: str
    fields: Mapping[str, Any]


@dataclass(frozen=True)
class DataFlashDamage:
    """Bytes the reader skipped (``kind`` ``"garbage"``) or could not finish reading at the
    end of the file (``"truncated"``), or a record whose fields did not decode (``"record"``)."""

    offset: int
    length_bytes: int
    kind: str
    reason: str


class _SequentialReader(DFReader.DFReader_binary):  # type: ignore[misc]
    """DFReader_binary without its up-front index and clock: records in file order only."""

    def init_arrays(self, progress_callback: Any = None) -> None:
        self.offsets: list[list[int]] = [[] for _ in range(256)]
        self.counts = [0] * 256
        self._count = 0
        self.name_to_id: dict[str, int] = {}
        self.id_to_name: dict[int, str] = {}
        self.offset = 0

    init_arrays_fast = init_arrays

    def init_clock(self) -> None:
        self.clock = None


_QUIET = io.StringIO()


class DataFlashLog:
    """An ArduPilot DataFlash log read with pymavlink, one record at a time (memory-mapped).

    :meth:`records` reads the file afresh on each call. :attr:`position` is the byte
    offset reached by the current reading (for progress).
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = os.fspath(path)
        try:
            self.size = os.path.getsize(self.path)
        except OSError as exc:
            raise InputError(f"{self.path}: cannot read the log: {exc.strerror}") from None
        self.position = 0

    def records(
        self, decode: Collection[str] | None = None
    ) -> Iterator[DataFlashRecord | DataFlashDamage]:
        """Every record in file order, with the damage between them. Only the fields of
        message types in ``decode`` are decoded (all when None); the others come with
        ``fields`` holding just ``TimeUS`` (when they have one)."""
        if self.size == 0:
            return
        reader = _quiet(lambda: _SequentialReader(self.path))
        try:
            yield from self._walk(reader, None if decode is None else frozenset(decode))
        finally:
            with contextlib.suppress(Exception):
                reader.close()

    def _walk(
        self, reader: Any, decode: frozenset[str] | None
    ) -> Iterator[DataFlashRecord | DataFlashDamage]:
        while True:
            before = reader.offset
            try:
                m = _quiet(reader.recv_msg)
            except Exception as exc:  # DFReader raises whatever its parsing hits
                yield DataFlashDamage(
                    before,
                    self.size - before,
                    "record",
                    f"reading stopped: {type(exc).__name__}: {str(exc)[:80]}",
                )
                return
            self.position = reader.offset
            if m is None:
                if before < self.size:
                    yield DataFlashDamage(
                        before,
                        self.size - before,
                        "truncated",
                        "the file ends inside a record (or with bytes that are no record)",
                    )
                return
            start = reader.offset - m.fmt.len
            if start > before:
                yield DataFlashDamage(before, start - before, "garbage", "bytes that are no record")
            name = m.get_type()
            try:
                if decode is None or name in decode:
                    fields = {c: getattr(m, c) for c in m.get_fieldnames()}
                else:
                    fields = {"TimeUS": m.TimeUS} if "TimeUS" in m.fmt.colhash else {}
            except Exception as exc:
                yield DataFlashDamage(
                    start,
                    m.fmt.len,
                    "record",
                    f"{name} fields do not decode ({type(exc).__name__})",
                )
                continue
            yield DataFlashRecord(start, name, MappingProxyType(fields))


def _quiet(call: Callable[[], Any]) -> Any:
    """``call()`` with stdout and stderr going nowhere: DFReader prints its complaints,
    and the importer reports them itself. (Cheaper than contextlib per record.)"""
    out, err = sys.stdout, sys.stderr
    sys.stdout = sys.stderr = _QUIET
    try:
        return call()
    finally:
        sys.stdout, sys.stderr = out, err
        if _QUIET.tell() > 1 << 16:
            _QUIET.seek(0)
            _QUIET.truncate()


__all__ = [
    "TLOG_TIMESTAMP_BYTES",
    "DataFlashDamage",
    "DataFlashLog",
    "DataFlashRecord",
    "FrameRecorder",
    "MavlinkSink",
    "TlogDamage",
    "TlogFrame",
    "battery_cells_mv",
    "clamp_int",
    "deg_e7",
    "heading_cdeg",
    "mav_enum",
    "read_tlog",
]
