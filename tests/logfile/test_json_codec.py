"""The JSON codec of MAVLink messages: schemas, NaN as null, strings, and the inverse.

(The codec lives in ``uav_energy.mavlink.json_codec``; its tests sit with the log format
they serve.)
"""

from __future__ import annotations

import json
import math
import tempfile
from pathlib import Path

import jsonschema
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.logfile import T0_NS, Link
from uav_energy.errors import InputError
from uav_energy.logfile import LogReader, LogWriter
from uav_energy.mavlink.dialect import MAVLink_esc_status_message, mavlink
from uav_energy.mavlink.json_codec import (
    dict_to_message,
    json_schema_for,
    message_to_dict,
    schema_name,
)

MESSAGE_TYPES = sorted(mavlink.mavlink_map.values(), key=lambda cls: cls.id)
C_RANGES = {
    "uint8_t": (0, 255),
    "int8_t": (-128, 127),
    "uint16_t": (0, 65535),
    "int16_t": (-32768, 32767),
    "uint32_t": (0, 4294967295),
    "int32_t": (-2147483648, 2147483647),
    "uint64_t": (0, 18446744073709551615),
    "int64_t": (-9223372036854775808, 9223372036854775807),
}


def _roundtrip(msg):
    """A message through a wire frame, a fresh parser, JSON text and back."""
    frame, decoded = Link().frame(msg)
    obj = json.loads(json.dumps(message_to_dict(decoded), allow_nan=False))
    return frame, decoded, obj, dict_to_message(obj)


def test_schema_name_is_mavlink_dialect_msgname():
    assert schema_name("ESC_TELEMETRY_1_TO_4") == "mavlink.ardupilotmega.ESC_TELEMETRY_1_TO_4"


def test_every_dialect_message_type_has_a_valid_2020_12_schema_with_every_field():
    for cls in MESSAGE_TYPES:
        schema = json_schema_for(cls)
        jsonschema.Draft202012Validator.check_schema(schema)
        assert schema["title"] == schema_name(cls.msgname)
        assert schema["type"] == "object"
        assert schema["required"] == [*cls.fieldnames, "_sysid", "_compid", "_seq", "_msgid"]
        assert schema["properties"]["_msgid"]["const"] == cls.id


def test_integer_fields_are_bounded_by_their_c_type_and_floats_allow_null():
    props = json_schema_for(mavlink.MAVLink_battery_status_message)["properties"]
    assert (props["id"]["minimum"], props["id"]["maximum"]) == C_RANGES["uint8_t"]
    assert (
        props["battery_remaining"]["minimum"],
        props["battery_remaining"]["maximum"],
    ) == C_RANGES["int8_t"]
    voltages = props["voltages"]
    assert (voltages["minItems"], voltages["maxItems"]) == (10, 10)
    assert (voltages["items"]["minimum"], voltages["items"]["maximum"]) == C_RANGES["uint16_t"]
    assert "unit mV" in voltages["description"]
    esc = json_schema_for(MAVLink_esc_status_message)["properties"]
    assert esc["time_usec"]["maximum"] == C_RANGES["uint64_t"][1]
    assert esc["voltage"]["items"]["type"] == ["number", "null"]
    assert (esc["rpm"]["items"]["minimum"], esc["rpm"]["items"]["maximum"]) == C_RANGES["int32_t"]
    text = json_schema_for(mavlink.MAVLink_statustext_message)["properties"]["text"]
    assert text == {"type": "string", "maxLength": 50, "description": "MAVLink char[50]"}


def test_json_schema_for_accepts_a_message_and_hands_out_copies():
    msg = mavlink.MAVLink_heartbeat_message(2, 3, 81, 4, 4, 3)
    first = json_schema_for(msg)
    first["properties"].clear()
    assert json_schema_for(mavlink.MAVLink_heartbeat_message)["properties"]["custom_mode"]


def test_message_to_dict_has_every_field_and_the_header():
    link = Link(sysid=42, compid=190)
    link.sender.seq = 17
    _, decoded = link.frame(mavlink.MAVLink_global_position_int_message(1, 2, 3, 4, 5, 6, 7, 8, 9))
    assert message_to_dict(decoded) == {
        "time_boot_ms": 1, "lat": 2, "lon": 3, "alt": 4, "relative_alt": 5,
        "vx": 6, "vy": 7, "vz": 8, "hdg": 9,
        "_sysid": 42, "_compid": 190, "_seq": 17, "_msgid": 33,
    }  # fmt: skip


def test_nan_and_infinity_become_null_and_null_becomes_nan():
    msg = MAVLink_esc_status_message(
        3, 99, [1, 2, 3, 4], [1.5, math.nan, math.inf, -math.inf], [0.0] * 4
    )
    _, _, obj, back = _roundtrip(msg)
    assert obj["voltage"] == [1.5, None, None, None]
    assert back.voltage[0] == 1.5 and all(math.isnan(v) for v in back.voltage[1:])
    jsonschema.validate(obj, json_schema_for(msg))


def test_char_array_is_a_string_and_any_byte_survives():
    text = "Battery 1 low: 3.52 V/cell"
    _, _, obj, back = _roundtrip(mavlink.MAVLink_statustext_message(4, text.encode(), 0, 0))
    assert obj["text"] == text
    raw = b"caf\xc3\xa9 \xff\x00tail"  # UTF-8, a stray byte and an embedded NUL
    frame, _, obj, back = _roundtrip(mavlink.MAVLink_statustext_message(4, raw, 7, 1))
    jsonschema.validate(obj, json_schema_for(back))
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    assert back.pack(mav) == frame


def test_bytes_given_for_a_uint8_array_become_a_list_of_ints():
    msg = mavlink.MAVLink_esc_telemetry_1_to_4_message(bytes([40, 41, 42, 43]), *([[0] * 4] * 5))
    assert message_to_dict(msg)["temperature"] == [40, 41, 42, 43]


def test_dict_to_message_restores_the_header_and_zeroes_a_missing_extension():
    _, _, obj, back = _roundtrip(mavlink.MAVLink_statustext_message(4, b"hi", 7, 1))
    assert (back.get_srcSystem(), back.get_srcComponent(), back.get_seq()) == (1, 1, 0)
    del obj["chunk_seq"]  # a MAVLink 2 extension field, absent in an older log
    assert dict_to_message(obj).chunk_seq == 0


def test_dict_to_message_rejects_unknown_ids_missing_and_ill_typed_fields():
    obj = message_to_dict(mavlink.MAVLink_heartbeat_message(2, 3, 81, 4, 4, 3))
    with pytest.raises(InputError, match="_msgid 99999"):
        dict_to_message({**obj, "_msgid": 99999})
    with pytest.raises(InputError, match="HEARTBEAT: field 'custom_mode' is missing"):
        dict_to_message({k: v for k, v in obj.items() if k != "custom_mode"})
    with pytest.raises(InputError, match="HEARTBEAT: field 'type'"):
        dict_to_message({**obj, "type": "quad"})


def test_a_message_the_dialect_does_not_define_is_not_encoded():
    unknown = mavlink.MAVLink_unknown(60000, bytearray(b"\xfd\x00" + bytes(10)))
    with pytest.raises(InputError, match="not in the ardupilotmega dialect"):
        message_to_dict(unknown)


# --- property: random messages survive the log and a re-pack ------------------------------


def _field(ctype, length, allow_nan):
    if ctype == "char":
        return st.binary(max_size=length).map(lambda b: b.rstrip(b"\0"))
    if ctype in ("float", "double"):
        element = st.floats(
            width=32 if ctype == "float" else 64, allow_nan=allow_nan, allow_infinity=allow_nan
        )
    else:
        element = st.integers(*C_RANGES[ctype])
    return st.lists(element, min_size=length, max_size=length) if length else element


@st.composite
def messages(draw, allow_nan=False):
    cls = draw(st.sampled_from(MESSAGE_TYPES))
    props = json_schema_for(cls)["properties"]
    values = []
    for name, ctype in zip(cls.fieldnames, cls.fieldtypes, strict=True):
        prop = props[name]
        length = prop.get("maxLength", prop.get("maxItems", 0))
        values.append(draw(_field(ctype, length, allow_nan)))
    return cls(*values)


def _through_a_log(msgs):
    """(sent frame, JSON object read back) for each message, via a real log file."""
    link = Link()
    sent = [link.frame(m) for m in msgs]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "property.mcap"
        with LogWriter(path, source="test:property") as w:
            for i, (frame, decoded) in enumerate(sent):
                w.write_mavlink(frame, decoded, T0_NS + i)
        with LogReader(path) as reader:
            objs = [obj for _, _, obj in reader.json_messages()]
    assert len(objs) == len(sent)
    return [(frame, obj) for (frame, _), obj in zip(sent, objs, strict=True)]


def _repack(obj):
    msg = dict_to_message(obj)
    mav = mavlink.MAVLink(None, srcSystem=obj["_sysid"], srcComponent=obj["_compid"])
    mav.seq = obj["_seq"]
    return msg, msg.pack(mav)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(messages(), min_size=1, max_size=6))
def test_random_finite_messages_survive_the_log_and_repack_to_identical_frames(msgs):
    for frame, obj in _through_a_log(msgs):
        assert _repack(obj)[1] == frame


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(messages(allow_nan=True), min_size=1, max_size=6))
def test_random_messages_with_nan_and_inf_keep_every_field_value_nan_aware(msgs):
    parser = mavlink.MAVLink(None)
    for frame, obj in _through_a_log(msgs):
        original = parser.parse_char(frame)
        restored, _ = _repack(obj)
        for name, ctype in zip(original.fieldnames, original.fieldtypes, strict=True):
            a, b = getattr(original, name), getattr(restored, name)
            if ctype in ("float", "double"):
                a_list, b_list = (a, b) if isinstance(a, list) else ([a], [b])
                for x, y in zip(a_list, b_list, strict=True):
                    assert (math.isnan(y) and not math.isfinite(x)) or y == pytest.approx(
                        x, rel=1e-12, abs=0.0
                    )
            else:
                assert a == b, name
