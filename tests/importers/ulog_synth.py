"""PX4 ULog files written byte by byte for the importer tests, by the ULog file format
(docs.px4.io, "ULog File Format"): a 16-byte header (``ULog`` 01 12 35, version 1, the
start time in us), a flag-bits message ``B``, then messages of a uint16 size, a uint8
type and the payload: formats ``F``, info ``I``, parameters ``P``, subscriptions ``A``,
data ``D`` and logged text ``L``. Written independently of pyulog, which reads them.

A topic is a name and its fields ``(type, name)``; ``timestamp`` (uint64_t, us since boot)
comes first, as PX4 logs it."""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass, field

_CODES = {
    "int8_t": "b",
    "uint8_t": "B",
    "int16_t": "h",
    "uint16_t": "H",
    "int32_t": "i",
    "uint32_t": "I",
    "int64_t": "q",
    "uint64_t": "Q",
    "float": "f",
    "double": "d",
    "bool": "?",
    "char": "c",
}


def _message(kind: str, payload: bytes) -> bytes:
    return struct.pack("<HB", len(payload), ord(kind)) + payload


def _typed_key(type_name: str, key: str) -> bytes:
    text = f"{type_name} {key}".encode()
    return bytes([len(text)]) + text


@dataclass
class Topic:
    """A topic's definition: its name and its fields after ``timestamp``."""

    name: str
    fields: Sequence[tuple[str, str]]
    multi_id: int = 0

    def format_text(self) -> str:
        body = ";".join(f"{t} {n}" for t, n in (("uint64_t", "timestamp"), *self.fields))
        return f"{self.name}:{body};"

    def pack(self, t_us: int, values: Sequence[float | int | bytes]) -> bytes:
        codes = "<Q" + "".join(_CODES[t] for t, _ in self.fields)
        return struct.pack(codes, t_us, *values)


@dataclass
class ULogWriter:
    """Collects a ULog's messages; :meth:`to_bytes` is the file."""

    start_us: int = 1_000_000
    _definitions: list[bytes] = field(default_factory=list)
    _data: list[bytes] = field(default_factory=list)
    _ids: dict[tuple[str, int], int] = field(default_factory=dict)
    _topics: dict[tuple[str, int], Topic] = field(default_factory=dict)

    def info(self, key: str, value: str) -> None:
        self._definitions.append(
            _message("I", _typed_key(f"char[{len(value)}]", key) + value.encode())
        )

    def parameter(self, name: str, value: float | int) -> None:
        if isinstance(value, int):
            self._definitions.append(
                _message("P", _typed_key("int32_t", name) + struct.pack("<i", value))
            )
        else:
            self._definitions.append(
                _message("P", _typed_key("float", name) + struct.pack("<f", value))
            )

    def topic(self, topic: Topic) -> None:
        """Define ``topic`` (its format, once per name) and subscribe to it."""
        if not any(t.name == topic.name for t in self._topics.values()):
            self._definitions.append(_message("F", topic.format_text().encode()))
        msg_id = len(self._ids)
        self._ids[(topic.name, topic.multi_id)] = msg_id
        self._topics[(topic.name, topic.multi_id)] = topic
        name = topic.name.encode()
        self._data.append(_message("A", struct.pack("<BH", topic.multi_id, msg_id) + name))

    def data(self, name: str, t_us: int, *values: float | int | bytes, multi_id: int = 0) -> None:
        topic = self._topics[(name, multi_id)]
        body = struct.pack("<H", self._ids[(name, multi_id)]) + topic.pack(t_us, values)
        self._data.append(_message("D", body))

    def text(self, t_us: int, message: str, level: int = 6) -> None:
        self._data.append(
            _message("L", struct.pack("<BQ", ord("0") + level, t_us) + message.encode())
        )

    def to_bytes(self) -> bytes:
        header = b"ULog\x01\x12\x35" + bytes([1]) + struct.pack("<Q", self.start_us)
        flags = _message("B", bytes(8) + bytes(8) + bytes(24))
        return header + flags + b"".join(self._definitions) + b"".join(self._data)


SHOW_BATTERY = Topic(
    "show_battery",
    [("float", "volts"), ("float", "amps"), ("float", "used"), ("float", "pct"), ("char", "tag")],
)
SHOW_MOTORS = Topic("show_motors", [("int32_t", f"rpm{k}") for k in range(4)])
SHOW_PWM = Topic("show_pwm", [("uint16_t", f"pwm{k}") for k in range(4)])
SHOW_POSITION = Topic("show_pos", [("double", "lat"), ("double", "lon"), ("float", "alt")])
SHOW_STATUS = Topic("show_status", [("uint8_t", "phase")])


def drone_show_log(duration_s: float = 60.0, rate_hz: float = 10.0) -> bytes:
    """A drone-show app's log: none of PX4's topics, only its own (battery, motor rpm,
    PWM commands, position), a hover at a steady load: 16 V falling to 15 V, 20 A (its
    charge counter integrates it), four rotors at 6000 rpm, PWM 1500 us."""
    w = ULogWriter()
    w.info("sys_name", "ShowDrone")
    w.parameter("SHOW_ID", 7)
    for topic in (SHOW_BATTERY, SHOW_MOTORS, SHOW_PWM, SHOW_POSITION, SHOW_STATUS):
        w.topic(topic)
    steps = int(duration_s * rate_hz)
    for n in range(steps + 1):
        t_s = n / rate_hz
        t_us = w.start_us + int(t_s * 1e6)
        used_mah = 20.0 * t_s / 3.6
        w.data("show_battery", t_us, 16.0 - t_s / duration_s, 20.0, used_mah, 90.0 - t_s / 10, b"A")
        w.data("show_motors", t_us + 100, *([6000] * 4))
        w.data("show_pwm", t_us + 200, *([1500] * 4))
        w.data("show_pos", t_us + 300, 47.0 + t_s * 1e-6, 8.0, 500.0 + t_s / 10)
        if n % 10 == 0:
            w.data("show_status", t_us + 400, 2)
    w.text(w.start_us, "show started")
    return w.to_bytes()
