"""A field map: which field of which log topic holds which quantity the monitor uses, and
in what unit (``docs/importers.md``, "Field maps").

For logs whose topics are not PX4's (a drone-show app's own ULog topics, say): a small
TOML file names, per section, the topic and, per quantity, its field(s) and unit::

    [battery]
    topic = "show_battery"
    voltage = { field = "volts", unit = "V" }
    current = { field = "amps", unit = "A" }

    [rotors]
    topic = "show_motors"
    speed = { fields = ["rpm0", "rpm1", "rpm2", "rpm3"], unit = "rpm" }

:func:`load_field_map` reads and checks the file on its own (sections, quantities, units:
one-line :class:`~uav_energy.errors.InputError` naming the file, the section and the key);
whether the topics and fields are in the log is checked when the log is read
(:mod:`uav_energy.importers.ulog_mapped`). Each quantity's values become the unit the
MAVLink builders take (V, A, mAh, %, mechanical rpm, us, deg, m, m/s) as
``raw * scale + offset``.
"""

from __future__ import annotations

import math
import os
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from uav_energy.errors import InputError

DOCS = 'docs/importers.md, "Field maps"'
HINT = f"fix the field map (its format: {DOCS})"

_RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)
_PWM_LOW_US, _PWM_SPAN_US = 1000.0, 1000.0

# quantity -> {unit: (scale, offset)} into the unit named after the arrow
_VOLTS = {"V": (1.0, 0.0), "mV": (1e-3, 0.0), "cV": (1e-2, 0.0)}  # -> V
_AMPS = {"A": (1.0, 0.0), "cA": (1e-2, 0.0), "mA": (1e-3, 0.0)}  # -> A, positive discharging
_CHARGE = {"mAh": (1.0, 0.0), "Ah": (1000.0, 0.0), "As": (1.0 / 3.6, 0.0)}  # -> mAh
_REMAINING = {"%": (1.0, 0.0), "fraction": (100.0, 0.0)}  # -> %
_SPEED = {"rpm": (1.0, 0.0), "rad/s": (_RPM_PER_RAD_S, 0.0), "erpm": (1.0, 0.0)}  # -> rpm
_OUTPUT = {"us": (1.0, 0.0), "fraction": (_PWM_SPAN_US, _PWM_LOW_US)}  # -> us
_ANGLE = {"deg": (1.0, 0.0), "degE7": (1e-7, 0.0), "rad": (180.0 / math.pi, 0.0)}  # -> deg
_LENGTH = {"m": (1.0, 0.0), "cm": (1e-2, 0.0), "mm": (1e-3, 0.0)}  # -> m
_VELOCITY = {"m/s": (1.0, 0.0), "cm/s": (1e-2, 0.0), "mm/s": (1e-3, 0.0)}  # -> m/s

MULTI = {"speed": 8, "output": 16}
"""Quantities of several fields (one per rotor, one per output), and how many at most."""

SECTIONS: dict[str, dict[str, dict[str, tuple[float, float]]]] = {
    "battery": {
        "voltage": _VOLTS,
        "current": _AMPS,
        "consumed": _CHARGE,
        "remaining": _REMAINING,
    },
    "rotors": {"speed": _SPEED},
    "commands": {"output": _OUTPUT},
    "position": {
        "latitude": _ANGLE,
        "longitude": _ANGLE,
        "altitude": _LENGTH,
        "x": _LENGTH,
        "y": _LENGTH,
        "z": _LENGTH,
        "vx": _VELOCITY,
        "vy": _VELOCITY,
        "vz": _VELOCITY,
    },
}
"""Each section's quantities and their units."""

_SETTINGS = {
    "battery": {"topic", "instance"},
    "rotors": {"topic", "instance", "pole_pairs"},
    "commands": {"topic", "instance"},
    "position": {"topic", "instance", "frame"},
}
GLOBAL = ("latitude", "longitude", "altitude")
LOCAL = ("x", "y", "z")
FRAMES = ("ned", "enu")
_TOML_POSITION = re.compile(r"\s*\(at line (\d+), column (\d+)\)\s*$")


@dataclass(frozen=True)
class Quantity:
    """One quantity of a section: its field(s) in the topic and how to scale them."""

    name: str
    fields: tuple[str, ...]
    unit: str
    scale: float
    offset: float = 0.0

    def si(self, raw: float) -> float:
        """A logged value in the unit the MAVLink builders take (see the module)."""
        return raw * self.scale + self.offset


@dataclass(frozen=True)
class Section:
    """One section of the map: a topic (instance ``instance``) and its quantities."""

    name: str
    topic: str
    quantities: Mapping[str, Quantity]
    instance: int = 0
    pole_pairs: int | None = None
    """Rotors in ``erpm``: electrical rpm per mechanical rpm."""
    frame: str = "ned"
    """Position: ``ned`` (x north, y east, z down) or ``enu`` (x east, y north, z up)."""

    @property
    def topic_name(self) -> str:
        """The topic as the log's topic list names it (``name[instance]`` beyond 0)."""
        return self.topic if self.instance == 0 else f"{self.topic}[{self.instance}]"

    def where(self, quantity: str | None = None) -> str:
        return f"[{self.name}]" + (f" {quantity}" if quantity else "")


@dataclass(frozen=True)
class FieldMap:
    """A checked field map (:func:`load_field_map`)."""

    path: Path
    sections: Mapping[str, Section]

    def section(self, name: str) -> Section | None:
        return self.sections.get(name)


def load_field_map(path: str | os.PathLike[str]) -> FieldMap:
    """Read and check the field map ``path`` (see the module); one-line
    :class:`InputError` for anything wrong in it."""
    p = Path(path)
    try:
        text = p.read_bytes().decode("utf-8")
    except OSError as exc:
        raise InputError(
            f"{p}: cannot read the field map: {exc.strerror}",
            hint=f"give the path of a TOML field map ({DOCS})",
        ) from None
    except UnicodeDecodeError as exc:
        raise InputError(
            f"{p}: byte {exc.start}: the field map is not UTF-8 text", hint=HINT
        ) from None
    return loads_field_map(text, source=p)


def loads_field_map(text: str, *, source: str | os.PathLike[str] = "<field map>") -> FieldMap:
    """A field map from TOML text; ``source`` names it in errors."""
    src = Path(source)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        message = str(err)
        m = _TOML_POSITION.search(message)
        where = f"line {m.group(1)}: " if m else ""
        if m:
            message = f"{message[: m.start()]} (column {m.group(2)})"
        raise InputError(f"{src}: {where}not valid TOML: {message}", hint=HINT) from None
    except RecursionError:
        raise InputError(
            f"{src}: not a field map: its TOML is nested too deeply (a map is two levels deep)",
            hint=HINT,
        ) from None
    sections = {}
    for name, body in data.items():
        if name not in SECTIONS:
            raise InputError(
                f"{src}: [{name}]: not a section of a field map; the sections are "
                f"{', '.join(SECTIONS)}",
                hint=HINT,
            )
        if not isinstance(body, dict):
            raise InputError(
                f"{src}: {name}: must be a section ([{name}] with topic = ... and its "
                f"quantities), got {_kind(body)}",
                hint=HINT,
            )
        sections[name] = _section(src, name, body)
    if not sections:
        raise InputError(
            f"{src}: the field map maps nothing: give at least one of the sections "
            f"{', '.join(f'[{s}]' for s in SECTIONS)}",
            hint=HINT,
        )
    return FieldMap(src, sections)


def _kind(value: Any) -> str:
    return {str: "a string", int: "a number", float: "a number", bool: "true/false"}.get(
        type(value), f"a {type(value).__name__}"
    )


def _section(src: Path, name: str, body: dict[str, Any]) -> Section:
    units = SECTIONS[name]
    known = _SETTINGS[name] | set(units)
    for key in body:
        if key not in known:
            raise InputError(
                f"{src}: [{name}] {key}: not a quantity or setting of [{name}]; it has "
                f"{', '.join(sorted(_SETTINGS[name]))} and the quantities {', '.join(units)}",
                hint=HINT,
            )
    topic = body.get("topic")
    if not isinstance(topic, str) or not topic.strip():
        got = "nothing" if topic is None else _kind(topic)
        raise InputError(
            f"{src}: [{name}] topic: must name the log topic that holds these fields "
            f'(topic = "..."), got {got}',
            hint=HINT,
        )
    instance = _whole(src, name, "instance", body.get("instance", 0), 0, 255)
    quantities = {q: _quantity(src, name, q, body[q]) for q in units if q in body}
    _complete(src, name, quantities)
    pole_pairs: int | None = None
    if name == "rotors":
        speed = quantities["speed"]
        if speed.unit == "erpm":
            if "pole_pairs" not in body:
                raise InputError(
                    f"{src}: [rotors] speed: unit erpm needs pole_pairs = N (the motor's "
                    "magnet poles / 2) to give the rotor's rpm",
                    hint=HINT,
                )
            pole_pairs = _whole(src, name, "pole_pairs", body["pole_pairs"], 1, 100)
            quantities["speed"] = Quantity("speed", speed.fields, "erpm", 1.0 / pole_pairs, 0.0)
        elif "pole_pairs" in body:
            raise InputError(
                f"{src}: [rotors] pole_pairs: only for speed in erpm (the speed is in "
                f"{speed.unit})",
                hint=HINT,
            )
    frame = body.get("frame", "ned")
    if frame not in FRAMES:
        raise InputError(
            f"{src}: [{name}] frame: must be one of {', '.join(map(repr, FRAMES))}, got {frame!r}",
            hint=HINT,
        )
    return Section(name, topic, quantities, instance, pole_pairs, frame)


def _whole(src: Path, section: str, key: str, value: Any, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise InputError(
            f"{src}: [{section}] {key}: must be a whole number from {lo} to {hi}, got {value!r}",
            hint=HINT,
        )
    return value


def _quantity(src: Path, section: str, name: str, spec: Any) -> Quantity:
    where = f"{src}: [{section}] {name}"
    many = name in MULTI
    shape = (
        '{ fields = ["a", "b", ...], unit = "..." }' if many else '{ field = "...", unit = "..." }'
    )
    if not isinstance(spec, dict):
        raise InputError(f"{where}: must be a table {shape}, got {_kind(spec)}", hint=HINT)
    key = "fields" if many else "field"
    for k in spec:
        if k in (key, "unit"):
            continue
        if k in ("field", "fields"):
            why = f"{name} takes {key}: {shape}"
        else:
            why = f"a quantity is {shape}"
        raise InputError(f"{where} {k}: not a key here: {why}", hint=HINT)
    units = SECTIONS[section][name]
    unit = spec.get("unit")
    if unit not in units:
        got = "no unit" if unit is None else repr(unit)
        raise InputError(f"{where}: unit must be one of {', '.join(units)}, got {got}", hint=HINT)
    raw = spec.get(key)
    if many:
        names = raw if isinstance(raw, list) else []
        if not (1 <= len(names) <= MULTI[name] and all(isinstance(f, str) and f for f in names)):
            raise InputError(
                f"{where}: fields must be a list of 1 to {MULTI[name]} field names, got {raw!r}",
                hint=HINT,
            )
        fields = tuple(str(f) for f in names)
    else:
        if not isinstance(raw, str) or not raw:
            raise InputError(f"{where}: field must be a field name, got {raw!r}", hint=HINT)
        fields = (raw,)
    scale, offset = units[unit]
    return Quantity(name, fields, unit, scale, offset)


def _complete(src: Path, section: str, q: Mapping[str, Quantity]) -> None:
    """Each section has what its messages need."""
    if section == "battery" and not ({"voltage", "current"} & set(q)):
        raise InputError(
            f"{src}: [battery]: needs voltage or current (or both); it has "
            f"{', '.join(q) or 'neither'}",
            hint=HINT,
        )
    needs = {"rotors": "speed", "commands": "output"}.get(section)
    if needs is not None and needs not in q:
        raise InputError(f"{src}: [{section}]: needs {needs}", hint=HINT)
    if section == "position":
        for group in (GLOBAL, LOCAL):
            have = [k for k in group if k in q]
            if have and len(have) < len(group):
                missing = [k for k in group if k not in q]
                raise InputError(
                    f"{src}: [position]: {', '.join(group)} go together: missing "
                    f"{', '.join(missing)}",
                    hint=HINT,
                )
        if not any(k in q for k in GLOBAL + LOCAL):
            raise InputError(
                f"{src}: [position]: needs latitude, longitude, altitude (global) or x, y, z "
                "(local), or both",
                hint=HINT,
            )


__all__ = [
    "DOCS",
    "MULTI",
    "SECTIONS",
    "FieldMap",
    "Quantity",
    "Section",
    "load_field_map",
    "loads_field_map",
]
