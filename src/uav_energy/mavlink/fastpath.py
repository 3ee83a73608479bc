"""A fast decoder for whole, unsigned MAVLink 2 frames of fixed-layout messages.

pymavlink parses a frame byte by byte through its state machine and checks the CRC in pure
Python (about 9 us a frame here). A recorded frame is already one whole frame, so this
decoder reads the header with one ``struct`` call, checks the CRC in C and unpacks the
payload with the message's own ``struct`` layout from the dialect, then builds the same
pymavlink message object pymavlink would (about 4 us a frame).

The CRC is MAVLink's CRC-16/MCRF4XX (X.25): the reflected form of CCITT polynomial 0x1021
with init 0xFFFF. ``binascii.crc_hqx`` is the non-reflected CCITT CRC, so the reflected one
is ``rev16(crc_hqx(rev8(data), rev16(init)))``, with rev8 reversing the bits of each byte
(a ``bytes.translate`` table) and rev16 those of the 16-bit result.

Only frames that need nothing else are decoded here: MAVLink 2, no incompatibility flags
(so unsigned), exactly one frame, a message id the dialect defines with no ``char`` fields,
and a good CRC. :func:`decode_frame` returns None for anything else, and the caller gives
that frame to pymavlink, which rejects or decodes it exactly as before.
"""

from __future__ import annotations

import binascii
import struct
from typing import Any

from uav_energy.mavlink.dialect import mavlink

_REV8 = bytes(int(f"{i:08b}"[::-1], 2) for i in range(256))
_HEADER = struct.Struct("<BBBBBBBHB")
_V2_MAGIC = 0xFD
_HEADER_LEN = 10


def crc_x25(data: bytes | bytearray, init: int = 0xFFFF) -> int:
    """MAVLink's CRC-16/MCRF4XX of ``data`` (the value pymavlink's ``x25crc`` computes)."""
    return _rev16(binascii.crc_hqx(data.translate(_REV8), _rev16(init)))


def _rev16(x: int) -> int:
    return (_REV8[x & 0xFF] << 8) | _REV8[x >> 8]


class _Layout:
    """How one message type's unpacked tuple becomes its constructor's arguments."""

    __slots__ = ("cls", "crc_extra", "fields", "flat", "size", "unpack")

    def __init__(self, cls: Any) -> None:
        self.cls = cls
        self.crc_extra = bytes((cls.crc_extra,))
        self.size = cls.unpacker.size
        self.unpack = cls.unpacker.unpack
        lengths = cls.lengths
        # constructor order -> (start in the unpacked tuple, array length)
        self.fields = tuple((sum(lengths[:o]), lengths[o]) for o in cls.orders)
        self.flat = all(n == 1 for n in lengths)


def _layouts() -> dict[int, _Layout]:
    out = {}
    for msg_id, cls in mavlink.mavlink_map.items():
        fmt = cls.unpacker.format
        if isinstance(fmt, bytes):
            fmt = fmt.decode()
        if "s" in fmt or "c" in fmt:
            continue  # strings are terminated and typed in pymavlink's own decode
        out[msg_id] = _Layout(cls)
    return out


_LAYOUTS = _layouts()
TAKES = frozenset(_LAYOUTS)
"""The message ids this decoder takes (fixed layout, no ``char`` fields)."""


def _unpack(frame: bytes) -> tuple[_Layout, tuple[Any, ...], tuple[int, ...]] | None:
    """The message's layout, its payload unpacked in wire order and the header fields
    (message id, incompat, compat, length, seq, system, component, crc, payload end) of a
    frame this decoder takes; else None."""
    n = len(frame)
    if n < _HEADER_LEN + 2 or frame[0] != _V2_MAGIC:
        return None
    _magic, mlen, incompat, compat, seq, sysid, compid, low, high = _HEADER.unpack_from(frame)
    if incompat or n != _HEADER_LEN + mlen + 2:
        return None
    msg_id = low | high << 16
    layout = _LAYOUTS.get(msg_id)
    if layout is None:
        return None
    end = _HEADER_LEN + mlen
    crc = frame[end] | frame[end + 1] << 8
    if crc != crc_x25(frame[1:end] + layout.crc_extra):
        return None
    payload = frame[_HEADER_LEN:end]
    if mlen < layout.size:
        payload += bytes(layout.size - mlen)  # MAVLink 2 drops trailing zero bytes
    elif mlen > layout.size:
        payload = payload[: layout.size]
    header = (msg_id, incompat, compat, mlen, seq, sysid, compid, crc, end)
    return layout, layout.unpack(payload), header


def unpack_frame(frame: bytes) -> tuple[int, int, tuple[Any, ...]] | None:
    """(message id, system id, payload values in wire order) of a frame :func:`decode_frame`
    takes, without building the message object; else None. :func:`wire_slices` says where
    each field's values are."""
    got = _unpack(frame)
    if got is None:
        return None
    _layout, values, header = got
    return header[0], header[5], values


def wire_slices(msg_id: int) -> dict[str, slice]:
    """Where each field of message ``msg_id`` lies in :func:`unpack_frame`'s values."""
    layout = _LAYOUTS[msg_id]
    names = layout.cls.fieldnames
    return {
        names[i]: slice(start, start + length) for i, (start, length) in enumerate(layout.fields)
    }


def decode_frame(frame: bytes) -> Any | None:
    """The pymavlink message in ``frame``, or None if this decoder does not take it."""
    got = _unpack(frame)
    if got is None:
        return None
    layout, values, (msg_id, incompat, compat, mlen, seq, sysid, compid, crc, end) = got
    if layout.flat:
        args = [values[start] for start, _ in layout.fields]
    else:
        args = [
            values[start] if length == 1 else list(values[start : start + length])
            for start, length in layout.fields
        ]
    m = layout.cls(*args)
    m._signed = False
    m._msgbuf = bytearray(frame)
    m._payload = frame[6:end]
    m._crc = crc
    m._header = mavlink.MAVLink_header(msg_id, incompat, compat, mlen, seq, sysid, compid)
    return m
