"""MAVLink messages as JSON objects, and the JSON Schema of each message type.

The log's decoded topics (``/mavlink/<MSGNAME>``, see ``docs/log_format.md``) hold one
JSON object per message: every field by its pymavlink field name, in declaration order,
plus the header keys ``_sysid``, ``_compid``, ``_seq`` and ``_msgid``.

Values keep MAVLink's own units (cA, mV, degE7, ...); nothing is converted here.

- integers stay integers; the schema bounds them by their C type;
- ``float``/``double`` fields are JSON numbers, except NaN and +-inf (not valid JSON),
  which become ``null``; MAVLink uses NaN for "unknown", and :func:`dict_to_message`
  turns ``null`` back into NaN;
- arrays are lists of their element type (``uint8_t[]`` given as bytes become lists of ints);
- ``char[N]`` arrays are strings: the wire bytes without trailing NULs, decoded as UTF-8
  with ``surrogateescape`` so that any byte survives the round trip (a byte that is not
  UTF-8 appears as a lone surrogate escape such as ``\\udcff`` in the JSON text).
"""

from __future__ import annotations

import copy
import functools
import inspect
import math
import re
from dataclasses import dataclass
from typing import Any

from uav_energy.errors import InputError
from uav_energy.mavlink.dialect import DIALECT, mavlink

HEADER_KEYS = ("_sysid", "_compid", "_seq", "_msgid")
JSON_SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"

_INT_RANGES = {
    "uint8_t": (0, 2**8 - 1),
    "int8_t": (-(2**7), 2**7 - 1),
    "uint16_t": (0, 2**16 - 1),
    "int16_t": (-(2**15), 2**15 - 1),
    "uint32_t": (0, 2**32 - 1),
    "int32_t": (-(2**31), 2**31 - 1),
    "uint64_t": (0, 2**64 - 1),
    "int64_t": (-(2**63), 2**63 - 1),
}
_FLOAT_TYPES = frozenset({"float", "double"})
_STRUCT_TOKEN = re.compile(r"(\d*)([xcbB?hHiIlLqQnNefdspP])")


@dataclass(frozen=True)
class _Field:
    """One message field: C element type, array length (0 = scalar; chars per string)."""

    name: str
    ctype: str
    length: int
    required: bool  # False for MAVLink 2 extension fields (they default to zero)


def schema_name(msgname: str) -> str:
    """The MCAP schema name of a message type: ``mavlink.ardupilotmega.<MSGNAME>``."""
    return f"mavlink.{DIALECT}.{msgname}"


def is_known(msg: Any) -> bool:
    """True if ``msg`` is a message of the dialect (not an unknown id or bad data)."""
    try:
        return mavlink.mavlink_map.get(msg.get_msgId()) is type(msg)
    except AttributeError:
        return False


@functools.cache
def _fields(cls: Any) -> tuple[_Field, ...]:
    """The fields of a message class, in declaration order.

    Array lengths are read from the class's struct format (one token per wire-ordered
    field), the one thing that certainly agrees with what ``pack`` writes.
    """
    fmt = cls.unpacker.format
    fmt = fmt.decode() if isinstance(fmt, bytes) else fmt
    tokens = _STRUCT_TOKEN.findall(fmt.lstrip("<>=!@"))
    wire = list(cls.ordered_fieldnames)
    if len(tokens) != len(wire):
        raise InputError(
            f"MAVLink message class {cls.__name__}: cannot map its struct format {fmt!r}"
        )
    lengths = {name: int(count or 0) for name, (count, _) in zip(wire, tokens, strict=True)}
    params = inspect.signature(cls.__init__).parameters
    optional = {n for n, p in params.items() if p.default is not inspect.Parameter.empty}
    return tuple(
        _Field(name, ctype, lengths[name], name not in optional)
        for name, ctype in zip(cls.fieldnames, cls.fieldtypes, strict=True)
    )


def _message_class(msg_class_or_msg: Any) -> Any:
    cls = msg_class_or_msg if isinstance(msg_class_or_msg, type) else type(msg_class_or_msg)
    if mavlink.mavlink_map.get(getattr(cls, "id", None)) is not cls:
        raise InputError(f"{cls.__name__} is not a message type of the {DIALECT} dialect")
    return cls


# --- message -> JSON object -------------------------------------------------------------


def _json_float(value: float) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def _json_value(value: Any, field: _Field) -> Any:
    if field.ctype == "char":
        raw = value.encode("utf-8", "surrogateescape") if isinstance(value, str) else bytes(value)
        return raw.rstrip(b"\0").decode("utf-8", "surrogateescape")
    if field.ctype in _FLOAT_TYPES:
        return [_json_float(v) for v in value] if field.length else _json_float(value)
    return [int(v) for v in value] if field.length else int(value)


def message_to_dict(msg: Any) -> dict[str, Any]:
    """The JSON object of a pymavlink message: its fields plus the header keys.

    Raises :class:`InputError` for a message the dialect does not define (its raw frame can
    still be logged).
    """
    if not is_known(msg):
        raise InputError(
            f"MAVLink message {msg.get_type()} (id {msg.get_msgId()}) is not in the {DIALECT} "
            "dialect; only its raw frame can be logged"
        )
    cls: Any = type(msg)
    out: dict[str, Any] = {}
    for field in _fields(cls):
        value = getattr(msg, f"_{field.name}_raw", None) if field.ctype == "char" else None
        if value is None:
            value = getattr(msg, field.name)
        out[field.name] = _json_value(value, field)
    header = msg.get_header()
    out["_sysid"] = int(header.srcSystem)
    out["_compid"] = int(header.srcComponent)
    out["_seq"] = int(header.seq)
    out["_msgid"] = int(msg.get_msgId())
    return out


# --- JSON Schema --------------------------------------------------------------------------


def _describe(cls: Any, field: _Field) -> str:
    ctype = f"{field.ctype}[{field.length}]" if field.length else field.ctype
    parts = [f"MAVLink {ctype}"]
    unit = cls.fieldunits_by_name.get(field.name)
    if unit:
        parts.append(f"unit {unit}")
    enum = cls.fieldenums_by_name.get(field.name)
    if enum:
        parts.append(f"enum {enum}")
    if field.ctype in _FLOAT_TYPES:
        parts.append("null = NaN or infinite (unknown)")
    if not field.required:
        parts.append("MAVLink 2 extension")
    return "; ".join(parts)


def _element_schema(ctype: str) -> dict[str, Any]:
    if ctype in _FLOAT_TYPES:
        return {"type": ["number", "null"]}
    low, high = _INT_RANGES[ctype]
    return {"type": "integer", "minimum": low, "maximum": high}


def _field_schema(cls: Any, field: _Field) -> dict[str, Any]:
    schema: dict[str, Any]
    if field.ctype == "char":
        # one code point per byte at most (surrogateescape maps a stray byte to one)
        schema = {"type": "string", "maxLength": max(1, field.length)}
    elif field.length:
        schema = {
            "type": "array",
            "items": _element_schema(field.ctype),
            "minItems": field.length,
            "maxItems": field.length,
        }
    else:
        schema = _element_schema(field.ctype)
    schema["description"] = _describe(cls, field)
    return schema


@functools.cache
def _schema(cls: Any) -> dict[str, Any]:
    properties = {field.name: _field_schema(cls, field) for field in _fields(cls)}
    byte = {"type": "integer", "minimum": 0, "maximum": 255}
    properties["_sysid"] = {**byte, "description": "MAVLink header: sender system id"}
    properties["_compid"] = {**byte, "description": "MAVLink header: sender component id"}
    properties["_seq"] = {**byte, "description": "MAVLink header: packet sequence number"}
    properties["_msgid"] = {
        "type": "integer",
        "const": int(cls.id),
        "description": "MAVLink message id",
    }
    doc = " ".join((cls.__doc__ or "").split())
    return {
        "$schema": JSON_SCHEMA_DIALECT,
        "title": schema_name(cls.msgname),
        "description": doc or f"MAVLink {cls.msgname}",
        "type": "object",
        "properties": properties,
        "required": list(properties),
        "additionalProperties": False,
    }


def json_schema_for(msg_class_or_msg: Any) -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of a message type's JSON object (built once per type)."""
    return copy.deepcopy(_schema(_message_class(msg_class_or_msg)))


# --- JSON object -> message ---------------------------------------------------------------


def _wire_value(value: Any, field: _Field) -> Any:
    if field.ctype == "char":
        return (value or "").encode("utf-8", "surrogateescape")
    if field.ctype in _FLOAT_TYPES:
        if field.length:
            return [math.nan if v is None else float(v) for v in value]
        return math.nan if value is None else float(value)
    if field.length:
        return [int(v) for v in value]
    return int(value)


def _zero(field: _Field) -> Any:
    if field.ctype == "char":
        return b""
    zero = 0.0 if field.ctype in _FLOAT_TYPES else 0
    return [zero] * field.length if field.length else zero


def dict_to_message(d: dict[str, Any]) -> Any:
    """The pymavlink message of a JSON object made by :func:`message_to_dict`.

    ``null`` floats become NaN; a missing extension field is zero (as on the wire); the
    header keys are restored into the message's header (``get_srcSystem()`` etc.), but
    ``pack(mav)`` takes system, component and sequence from ``mav``, as pymavlink does.
    Raises :class:`InputError` naming the message type and field when ``d`` does not fit.
    """
    msgid = d.get("_msgid")
    cls = mavlink.mavlink_map.get(msgid) if isinstance(msgid, int) else None
    if cls is None:
        raise InputError(f"MAVLink JSON object: _msgid {msgid!r} is not a {DIALECT} message id")
    values = []
    for field in _fields(cls):
        if field.name not in d:
            if field.required:
                raise InputError(f"MAVLink JSON {cls.msgname}: field '{field.name}' is missing")
            values.append(_zero(field))
            continue
        try:
            values.append(_wire_value(d[field.name], field))
        except (TypeError, ValueError, AttributeError) as exc:
            raise InputError(
                f"MAVLink JSON {cls.msgname}: field '{field.name}' = {d[field.name]!r} "
                f"does not fit {field.ctype}: {exc}"
            ) from None
    msg = cls(*values)
    msg._header = mavlink.MAVLink_header(
        msgid,
        seq=int(d.get("_seq", 0)),
        srcSystem=int(d.get("_sysid", 0)),
        srcComponent=int(d.get("_compid", 0)),
    )
    return msg


__all__ = [
    "HEADER_KEYS",
    "dict_to_message",
    "is_known",
    "json_schema_for",
    "message_to_dict",
    "schema_name",
]
