"""DataFlash logs written byte by byte for the importer tests: FMT records that define
message types, then records of them (ArduPilot's layout: A3 95, the type id, the packed
columns; FMT is type 0x80)."""

from __future__ import annotations

import struct
from collections.abc import Callable
from pathlib import Path

# DataFlash format characters -> struct codes (N: char[16], the PARM name)
_STRUCT = {"Q": "Q", "B": "B", "f": "f", "H": "H", "h": "h", "I": "I", "M": "B", "N": "16s"}


def _codes(fmt: str) -> str:
    return "<" + "".join(_STRUCT[c] for c in fmt)


def fmt_record(type_id: int, name: str, fmt: str, columns: str) -> bytes:
    """The FMT record defining message ``name`` (type ``type_id``) with these columns."""
    length = 3 + struct.calcsize(_codes(fmt))
    body = struct.pack(
        "<BB4s16s64s", type_id, length, name.encode(), fmt.encode(), columns.encode()
    )
    return b"\xa3\x95\x80" + body


def record(type_id: int, fmt: str, *values: float | bytes) -> bytes:
    """One record of type ``type_id`` whose FMT said ``fmt``."""
    return bytes([0xA3, 0x95, type_id]) + struct.pack(_codes(fmt), *values)


PARM_FMT = fmt_record(0x8F, "PARM", "QNf", "TimeUS,Name,Value")


def parm(t_us: int, name: str, value: float) -> bytes:
    """A PARM record (needs :data:`PARM_FMT` before it)."""
    return record(0x8F, "QNf", t_us, name.encode(), value)


def sagging_battery_log(
    path: Path,
    volts: Callable[[float], float],
    *,
    low_volt: float = 14.0,
    params: tuple[tuple[str, float], ...] = (),
    armed_at_us: int = 1_000_000,
) -> None:
    """BAT at 10 Hz for 30 s from 1 s, the voltage ``volts(t_s)`` (t from the first record),
    BATT_LOW_VOLT ``low_volt``, armed (EV 10) at ``armed_at_us``; no ERR record."""
    data = bytearray(PARM_FMT)
    data += fmt_record(0x83, "BAT", "Qfff", "TimeUS,Volt,Curr,CurrTot")
    data += fmt_record(0x85, "EV", "QB", "TimeUS,Id")
    data += parm(900_000, "BATT_LOW_VOLT", low_volt)
    for name, value in params:
        data += parm(900_000, name, value)
    armed = False
    for k in range(300):
        t = 1_000_000 + k * 100_000
        if not armed and t >= armed_at_us:
            data += record(0x85, "QB", t, 10)
            armed = True
        data += record(0x83, "Qfff", t, volts(k * 0.1), 10.0, k * 0.3)
    path.write_bytes(bytes(data))
