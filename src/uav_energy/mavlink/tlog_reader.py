"""MAVLink telemetry logs (QGroundControl / MAVProxy ``.tlog``), record by record.

Each record is an 8-byte big-endian timestamp, microseconds since the Unix epoch,
followed by one MAVLink 1 or 2 frame. :func:`read_tlog` yields each frame with its bytes
exactly as stored, decoded by the project's dialect, and every stretch it could not use
(a frame failing its CRC, bytes between records, a record cut short) with its byte offset.

The file is split into records here rather than by ``mavutil.mavlogfile``, which reads
through the module-global dialect byte by byte and does not say where a frame started or
what it skipped; pymavlink's ``MAVLink.decode`` checks each frame's length and CRC (and
raises bare ``MAVError``, caught here).
"""

from __future__ import annotations

import mmap
import os
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from uav_energy.mavlink.dialect import mavlink

TLOG_TIMESTAMP_BYTES = 8
_V1, _V2 = 0xFE, 0xFD
_SIGNATURE_BYTES = 13
# A timestamp that can start a record when re-synchronising: 2000-01-01 .. 2100-01-01 (us).
_PLAUSIBLE_US = (946_684_800_000_000, 4_102_444_800_000_000)
_RESYNC_WINDOW_US = 24 * 3600 * 1_000_000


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


__all__ = ["TLOG_TIMESTAMP_BYTES", "TlogDamage", "TlogFrame", "read_tlog"]
