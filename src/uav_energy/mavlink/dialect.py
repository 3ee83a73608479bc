"""The MAVLink dialect the project speaks: MAVLink 2, ardupilotmega, plus the common.xml
messages pymavlink 2.4.50's bundled dialects lack.

PX4 streams ESC_STATUS (291) and ESC_INFO (290), and TIME_ESTIMATE_TO_TARGET (380) is
how a flight stack reports remaining time; none of them is in pymavlink 2.4.50's
ardupilotmega module. They are defined here from their common.xml field lists and
registered in the dialect's message map, so the one parser decodes them. Their CRC
extras are computed the way mavgen computes them (and checked against the published
values in the tests: 10, 251 and 232).

This is the only place that chooses the dialect; nothing reads MAVLINK20 or
MAVLINK_DIALECT from the environment elsewhere.
"""

from __future__ import annotations

import os
import struct
from typing import Any

os.environ["MAVLINK20"] = "1"  # before pymavlink.mavutil is imported anywhere

from pymavlink.dialects.v20 import ardupilotmega as mavlink
from pymavlink.generator.mavcrc import x25crc

from uav_energy.errors import InputError

DIALECT = "ardupilotmega"

_FORMATS = {
    "uint8_t": ("B", 1),
    "int8_t": ("b", 1),
    "char": ("s", 1),
    "uint16_t": ("H", 2),
    "int16_t": ("h", 2),
    "uint32_t": ("I", 4),
    "int32_t": ("i", 4),
    "float": ("f", 4),
    "uint64_t": ("Q", 8),
    "int64_t": ("q", 8),
    "double": ("d", 8),
}


def crc_extra(name: str, fields: list[tuple[str, str, int]]) -> int:
    """mavgen's message checksum over the wire-ordered base fields (type, name, array length)."""
    crc = x25crc()
    crc.accumulate_str(name + " ")
    for ftype, fname, alen in _wire_order(fields):
        crc.accumulate_str(ftype + " ")
        crc.accumulate_str(fname + " ")
        if alen:
            crc.accumulate([alen])
    return (crc.crc & 0xFF) ^ (crc.crc >> 8)


def _wire_order(fields: list[tuple[str, str, int]]) -> list[tuple[str, str, int]]:
    """Base fields sorted by element size, largest first (stable), as MAVLink serialises them."""
    return sorted(fields, key=lambda f: -_FORMATS[f[0]][1])


def define_message(
    msg_id: int, name: str, fields: list[tuple[str, str, int]], doc: str = ""
) -> type:
    """Build and register a pymavlink message class for a message of the given base fields.

    ``fields`` are (c type, name, array length or 0) in declaration order.
    """
    if msg_id in mavlink.mavlink_map:
        return mavlink.mavlink_map[msg_id]
    wire = _wire_order(fields)
    names = [f[1] for f in fields]
    wire_names = [f[1] for f in wire]
    fmt = "<" + "".join(
        (f"{alen}{_FORMATS[t][0]}" if alen else _FORMATS[t][0]) for t, _, alen in wire
    )
    unpacker = struct.Struct(fmt)

    def __init__(self: Any, *values: Any) -> None:  # noqa: N807  (becomes the class __init__)
        mavlink.MAVLink_message.__init__(self, msg_id, name)
        self._fieldnames = names
        self._instance_field = None
        self._instance_offset = -1
        for fname, value in zip(names, values, strict=True):
            setattr(self, fname, value)

    def pack(self: Any, mav: Any, force_mavlink1: bool = False) -> bytes:
        flat: list[Any] = []
        for ftype, fname, alen in wire:
            value = getattr(self, fname)
            if alen and ftype != "char":
                flat.extend(value)
            else:
                flat.append(value)
        return self._pack(mav, cls.crc_extra, unpacker.pack(*flat), force_mavlink1=force_mavlink1)  # type: ignore[attr-defined]

    cls = type(
        f"MAVLink_{name.lower()}_message",
        (mavlink.MAVLink_message,),
        {
            "__doc__": doc,
            "id": msg_id,
            "msgname": name,
            "fieldnames": names,
            "ordered_fieldnames": wire_names,
            "fieldtypes": [f[0] for f in fields],
            "fielddisplays_by_name": {},
            "fieldenums_by_name": {},
            "fieldunits_by_name": {},
            "native_format": bytearray(
                ("<" + "".join(_FORMATS[t][0] for t, _, _ in wire)).encode()
            ),
            "orders": [wire_names.index(n) for n in names],
            "lengths": [max(1, f[2]) for f in wire],
            "array_lengths": [f[2] for f in wire],
            "crc_extra": crc_extra(name, fields),
            "unpacker": unpacker,
            "instance_field": None,
            "instance_offset": -1,
            "__init__": __init__,
            "pack": pack,
        },
    )
    mavlink.mavlink_map[msg_id] = cls
    setattr(mavlink, f"MAVLINK_MSG_ID_{name}", msg_id)
    setattr(mavlink, cls.__name__, cls)  # reachable like the generated classes
    return cls


ESC_INFO_FIELDS = [
    ("uint8_t", "index", 0),
    ("uint64_t", "time_usec", 0),
    ("uint16_t", "counter", 0),
    ("uint8_t", "count", 0),
    ("uint8_t", "connection_type", 0),
    ("uint8_t", "info", 0),
    ("uint16_t", "failure_flags", 4),
    ("uint32_t", "error_count", 4),
    ("int16_t", "temperature", 4),
]
ESC_STATUS_FIELDS = [
    ("uint8_t", "index", 0),
    ("uint64_t", "time_usec", 0),
    ("int32_t", "rpm", 4),
    ("float", "voltage", 4),
    ("float", "current", 4),
]
TIME_ESTIMATE_TO_TARGET_FIELDS = [
    ("int32_t", "safe_return", 0),
    ("int32_t", "land", 0),
    ("int32_t", "mission_next_item", 0),
    ("int32_t", "mission_end", 0),
    ("int32_t", "commanded_action", 0),
]

MAVLink_esc_info_message = define_message(
    290, "ESC_INFO", ESC_INFO_FIELDS, "ESC information (common.xml)"
)
MAVLink_esc_status_message = define_message(
    291, "ESC_STATUS", ESC_STATUS_FIELDS, "ESC rpm, voltage and current (common.xml)"
)
MAVLink_time_estimate_to_target_message = define_message(
    380,
    "TIME_ESTIMATE_TO_TARGET",
    TIME_ESTIMATE_TO_TARGET_FIELDS,
    "Time to safe return, landing, next and last mission item, s (-1 = unknown) (common.xml)",
)


def mav_enum(name: str) -> int:
    """The value of a MAVLink enum entry of the dialect, e.g. ``MAV_TYPE_QUADROTOR``."""
    value = getattr(mavlink, name, None)
    if not isinstance(value, int):
        raise InputError(f"{name} is not a MAVLink enum entry of the dialect")
    return value


__all__ = ["DIALECT", "crc_extra", "define_message", "mav_enum", "mavlink"]
