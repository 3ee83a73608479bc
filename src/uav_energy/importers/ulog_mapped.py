"""A ULog's own topics read through a field map (:mod:`.field_map`), into the MAVLink
messages the built-in PX4 mapping makes (``docs/importers.md``, "Field maps").

- ``[battery]`` -> BATTERY_STATUS (battery 0: pack voltage, current, consumed mAh,
  remaining %) and SYS_STATUS, as ``battery_status`` is converted;
- ``[rotors]`` -> ESC_STATUS, one message per four rotors, mechanical rpm (as PX4's
  ``esc_status``: replay with pole pairs 1);
- ``[commands]`` -> SERVO_OUTPUT_RAW, port 0, outputs in us;
- ``[position]`` -> GLOBAL_POSITION_INT (latitude, longitude, altitude; the altitude above
  the topic's first one as ``relative_alt``) and/or LOCAL_POSITION_NED (x, y, z).

Each at its topic's own ``timestamp`` (us since boot), merged with the built-in topics by
:mod:`.ulog`. A mapped section replaces the built-in topic of the same quantity (``[battery]``
replaces ``battery_status``). Nothing here reads the file: :mod:`.ulog` loads the topics
with pyulog and hands them over; this module checks them against the map (one-line
:class:`~uav_energy.errors.InputError`: a topic or field not in the log, naming the ones
that are; a field that is not a number) and builds the messages.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection, Iterable
from typing import Any, Protocol

from uav_energy.errors import InputError
from uav_energy.importers.field_map import (
    DOCS,
    GLOBAL,
    HINT,
    LOCAL,
    MULTI,
    SECTIONS,
    FieldMap,
    Section,
)
from uav_energy.importers.report import name_list
from uav_energy.mavlink import encode

NAN = math.nan
NUMERIC = frozenset(
    {
        "int8_t",
        "uint8_t",
        "int16_t",
        "uint16_t",
        "int32_t",
        "uint32_t",
        "int64_t",
        "uint64_t",
        "float",
        "double",
    }
)
_ROTORS_PER_MESSAGE = 4
REPLACES = {
    "battery": ("battery_status",),
    "rotors": ("esc_status",),
    "commands": ("actuator_outputs",),
}
"""The built-in topics a mapped section takes the place of (position: see
:func:`replaced_topics`)."""
REFUSAL_HINT = f"give a field map: --field-map FILE.toml ({DOCS})"

Emit = Callable[[Any, int], None]


class Columns(Protocol):
    """A topic's rows by column (the importer's ``_Topic``)."""

    def col(self, fieldname: str) -> list[Any]: ...


def topic_list(names: Iterable[str]) -> str:
    """``"3 topics: a, b, c"`` (the first ten, and how many more)."""
    return name_list(names, "topic")


def refusal(src: object, converted: Iterable[str], log_topics: Collection[str]) -> InputError:
    """The one line for a ULog that holds none of the topics the importer converts for
    the monitor: what it does hold, and the field map that would read it."""
    return InputError(
        f"{src}: ulog: none of the topics the importer converts for the monitor "
        f"({', '.join(converted)}) is in this log; it holds {topic_list(log_topics)}",
        hint=REFUSAL_HINT,
    )


def replaced_topics(fmap: FieldMap) -> dict[str, str]:
    """Built-in topic -> the section of ``fmap`` that replaces it."""
    out = {t: name for name, topics in REPLACES.items() if name in fmap.sections for t in topics}
    pos = fmap.section("position")
    if pos is not None:
        if "latitude" in pos.quantities:
            out["vehicle_global_position"] = "position"
        if "x" in pos.quantities:
            out["vehicle_local_position"] = "position"
    return out


_MESSAGES = {
    "battery": "BATTERY_STATUS and SYS_STATUS",
    "rotors": "ESC_STATUS",
    "commands": "SERVO_OUTPUT_RAW port 0",
}


def describe(fmap: FieldMap) -> str:
    """The report's note: which topic became which messages, from which fields."""
    parts = []
    for section in fmap.sections.values():
        if section.name == "position":
            kinds = [
                m
                for m, group in (("GLOBAL_POSITION_INT", GLOBAL), ("LOCAL_POSITION_NED", LOCAL))
                if group[0] in section.quantities
            ]
            made = " and ".join(kinds)
        else:
            made = _MESSAGES[section.name]
        fields = ", ".join(
            f"{q.name} = {'/'.join(q.fields)} ({q.unit})" for q in section.quantities.values()
        )
        parts.append(f"{section.where()} {section.topic_name} -> {made} ({fields})")
    return f"read through the field map {fmap.path}: " + "; ".join(parts)


def check_topics(fmap: FieldMap, src: object, log_topics: Collection[str]) -> None:
    """Every mapped topic is one the log has data of."""
    for section in fmap.sections.values():
        if section.topic_name not in log_topics:
            raise InputError(
                f"{fmap.path}: {section.where()} topic {section.topic_name!r} is not in {src}; "
                f"it holds {topic_list(log_topics)}",
                hint=HINT,
            )


def columns(
    fmap: FieldMap, section: Section, fields: dict[str, str], data: dict[str, Any]
) -> dict[str, list[float]]:
    """The section's quantities as columns in the builders' units (``timestamp`` and one
    column per quantity, ``speed[k]`` / ``output[k]`` for the multi-field ones; a quantity
    the map does not give is NaN). ``fields``: the topic's field -> type, ``data``: its
    values by field (pyulog's)."""
    where = f"{fmap.path}: {section.where()}"
    if "timestamp" not in data:
        raise InputError(
            f"{where}: topic {section.topic_name} has no timestamp field (us since boot): its "
            "rows have no time",
            hint="a ULog topic's first field is its uint64_t timestamp",
        )
    n = len(data["timestamp"])
    out: dict[str, list[float]] = {"timestamp": [int(t) for t in data["timestamp"]]}
    for q in section.quantities.values():
        for k, name in enumerate(q.fields):
            kind = fields.get(name)
            if kind is None:
                raise InputError(
                    f"{where} {q.name}: field {name!r} is not in topic {section.topic_name}; "
                    f"its fields are {_field_list(fields)}",
                    hint=HINT,
                )
            if kind not in NUMERIC:
                raise InputError(
                    f"{where} {q.name}: field {name!r} of topic {section.topic_name} is "
                    f"{kind}, not a number",
                    hint=HINT,
                )
            key = f"{q.name}[{k}]" if q.name in MULTI else q.name
            out[key] = [q.si(float(v)) for v in data[name]]
    for name in SECTIONS[section.name]:
        if name not in section.quantities and name not in MULTI:
            out[name] = [NAN] * n
    return out


def _field_list(fields: dict[str, str], limit: int = 20) -> str:
    """A topic's fields in its own order with their types, the first ``limit``."""
    named = [f"{name} ({kind})" for name, kind in fields.items() if name != "timestamp"]
    more = f" and {len(named) - limit} more" if len(named) > limit else ""
    return ", ".join(named[:limit]) + more


class MappedMessages:
    """The handlers of the mapped sections' rows: ``handler(section)(topic, i, t_us,
    t_ns)`` emits that row's messages."""

    def __init__(self, fmap: FieldMap, emit: Emit) -> None:
        self.fmap = fmap
        self.emit = emit
        self._first_alt_m: float = NAN

    def handler(self, section: Section) -> Callable[[Any, int, int, int], None]:
        return {
            "battery": self._battery,
            "rotors": self._rotors,
            "commands": self._commands,
            "position": self._position,
        }[section.name]

    def _battery(self, tp: Columns, i: int, t_us: int, t_ns: int) -> None:
        volts, amps = tp.col("voltage")[i], tp.col("current")[i]
        remaining = tp.col("remaining")[i]
        self.emit(
            encode.battery_status(
                battery_id=0,
                pack_voltage_v=volts,
                current_a=amps,
                consumed_mah=tp.col("consumed")[i],
                consumed_energy_j=None,
                remaining_pct=remaining,
                charge_state=0,  # MAV_BATTERY_CHARGE_STATE_UNDEFINED: the map says nothing
                as_logged=True,
            ),
            t_ns,
        )
        self.emit(
            encode.sys_status(
                voltage_v=volts,
                current_a=amps,
                remaining_pct=remaining,
                sensors=(0, 0, 0),
                load=0,
                as_logged=True,
            ),
            t_ns,
        )

    def _rotors(self, tp: Columns, i: int, t_us: int, t_ns: int) -> None:
        section = self.fmap.sections["rotors"]
        count = len(section.quantities["speed"].fields)
        for first in range(0, count, _ROTORS_PER_MESSAGE):
            ks = range(first, first + _ROTORS_PER_MESSAGE)
            self.emit(
                encode.esc_status(
                    index=first,
                    time_usec=t_us,
                    rpm=[tp.col(f"speed[{k}]")[i] if k < count else 0 for k in ks],
                    voltages_v=[NAN] * _ROTORS_PER_MESSAGE,
                    currents_a=[NAN] * _ROTORS_PER_MESSAGE,
                ),
                t_ns,
            )

    def _commands(self, tp: Columns, i: int, t_us: int, t_ns: int) -> None:
        count = len(self.fmap.sections["commands"].quantities["output"].fields)
        outputs = [tp.col(f"output[{k}]")[i] for k in range(count)]
        self.emit(encode.servo_output_raw(time_usec=t_us, port=0, outputs_us=outputs), t_ns)

    def _position(self, tp: Columns, i: int, t_us: int, t_ns: int) -> None:
        section = self.fmap.sections["position"]
        vel = _ned(section, tp.col("vx")[i], tp.col("vy")[i], tp.col("vz")[i])
        if GLOBAL[0] in section.quantities:
            alt = tp.col("altitude")[i]
            if math.isnan(self._first_alt_m) and math.isfinite(alt):
                self._first_alt_m = alt  # the take-off point: relative_alt is above it
            self.emit(
                encode.global_position_int(
                    time_boot_ms=t_us // 1000,
                    lat_deg=tp.col("latitude")[i],
                    lon_deg=tp.col("longitude")[i],
                    alt_amsl_m=alt,
                    rel_alt_m=alt - self._first_alt_m,
                    vel_ned_m_s=vel,
                ),
                t_ns,
            )
        if LOCAL[0] in section.quantities:
            pos = _ned(section, tp.col("x")[i], tp.col("y")[i], tp.col("z")[i])
            self.emit(
                encode.local_position_ned(
                    time_boot_ms=t_us // 1000, pos_ned_m=pos, vel_ned_m_s=vel
                ),
                t_ns,
            )


def _ned(section: Section, x: float, y: float, z: float) -> tuple[float, float, float]:
    """A vector of the map's frame in NED (ENU: x east, y north, z up)."""
    return (y, x, -z) if section.frame == "enu" else (x, y, z)


__all__ = [
    "NUMERIC",
    "REFUSAL_HINT",
    "REPLACES",
    "MappedMessages",
    "check_topics",
    "columns",
    "refusal",
    "replaced_topics",
    "topic_list",
]
