"""What an import did: the frozen :class:`ImportReport`, and the pieces that collect it.

The report is returned to the caller and also written into the converted log, as one
JSON message on :data:`REPORT_TOPIC` (schema :data:`REPORT_SCHEMA_NAME`), so a log says
itself what it was made from and what was lost on the way.
"""

from __future__ import annotations

import copy
from collections import Counter
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

REPORT_TOPIC = "/import/report"
REPORT_SCHEMA_NAME = "uav_energy.ImportReport"

FORMATS = ("tlog", "dataflash", "ulog", "betaflight")
"""The formats :func:`uav_energy.importers.import_log` reads, by the names reports use."""

IDENTITY_KEYS = ("autopilot_uid", "board", "serial", "firmware", "name")
"""What an import may learn of the vehicle's identity (:meth:`ReportBuilder.identify`): the
autopilot's unique id, its board, the vehicle's serial number, the firmware, the name its
owner gave it. Written into the imported log's metadata as ``vehicle_<key>``."""
IDENTITY_METADATA_PREFIX = "vehicle_"


@dataclass(frozen=True)
class Skipped:
    """Source records of one kind that were not converted, and why."""

    source: str
    """Source topic or message type, e.g. ``RCOU``, ``actuator_outputs``, ``ATTITUDE``."""
    count: int
    reason: str


@dataclass(frozen=True)
class Problem:
    """Damage found in the source file: where (byte offset, None if unknown) and what."""

    offset: int | None
    length_bytes: int | None
    reason: str

    def __str__(self) -> str:
        where = "" if self.offset is None else f"byte {self.offset}: "
        size = "" if self.length_bytes is None else f" ({self.length_bytes} bytes)"
        return f"{where}{self.reason}{size}"


@dataclass(frozen=True)
class ImportReport:
    """The outcome of converting one log into the project's MCAP format.

    Times are Unix-epoch ns of the first and last message written (None if none was), and
    of the first and last record of the source as a whole, converted or not, in the same
    time base (``source_*``: a ULog's header start and last timestamp, say).
    ``written`` counts MAVLink messages per type (``RAW``: frames of a message id the
    dialect does not know, kept on the raw topic only); ``read`` counts source records
    per source topic / message type; ``skipped`` says what was not converted and why;
    ``problems`` is damage in the source; ``warnings`` are limits of the conversion the
    user should know (a fallback time base, no rotor speed); ``notes`` say how things
    were derived (a reconstructed mission).
    """

    source: str
    format: str
    output: str
    written: Mapping[str, int]
    read: Mapping[str, int]
    skipped: tuple[Skipped, ...]
    problems: tuple[Problem, ...]
    warnings: tuple[str, ...]
    notes: tuple[str, ...]
    time_base: str
    start_unix_ns: int | None
    end_unix_ns: int | None
    source_start_unix_ns: int | None
    source_end_unix_ns: int | None

    @property
    def messages_written(self) -> int:
        return sum(self.written.values())

    @property
    def duration_s(self) -> float:
        """Log time from the first to the last message written, s (0 if fewer than two)."""
        if self.start_unix_ns is None or self.end_unix_ns is None:
            return 0.0
        return (self.end_unix_ns - self.start_unix_ns) / 1e9

    @property
    def source_duration_s(self) -> float:
        """Log time the source spans, converted or not, s (0 if unknown)."""
        if self.source_start_unix_ns is None or self.source_end_unix_ns is None:
            return 0.0
        return (self.source_end_unix_ns - self.source_start_unix_ns) / 1e9

    def to_json(self) -> dict[str, Any]:
        """The JSON object written on :data:`REPORT_TOPIC` (matches :data:`REPORT_JSON_SCHEMA`)."""
        return {
            "source": self.source,
            "format": self.format,
            "output": self.output,
            "written": dict(sorted(self.written.items())),
            "read": dict(sorted(self.read.items())),
            "skipped": [
                {"source": s.source, "count": s.count, "reason": s.reason} for s in self.skipped
            ],
            "problems": [
                {"offset": p.offset, "length_bytes": p.length_bytes, "reason": p.reason}
                for p in self.problems
            ],
            "warnings": list(self.warnings),
            "notes": list(self.notes),
            "time_base": self.time_base,
            "start_unix_ns": self.start_unix_ns,
            "end_unix_ns": self.end_unix_ns,
            "duration_s": self.duration_s,
            "source_start_unix_ns": self.source_start_unix_ns,
            "source_end_unix_ns": self.source_end_unix_ns,
            "source_duration_s": self.source_duration_s,
        }

    def summary(self) -> str:
        """A few lines for a terminal: what was written, what went wrong."""
        lines = [
            f"{self.source} ({self.format}, {self.source_duration_s:.1f} s) -> {self.output}: "
            f"{self.messages_written} MAVLink messages over {self.duration_s:.1f} s; "
            f"time base: {self.time_base}"
        ]
        lines += [f"problem: {p}" for p in self.problems]
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)


def name_list(names: Iterable[str], noun: str = "topic", limit: int = 10) -> str:
    """What a log holds, for a one-line error: ``"3 topics: a, b, c"``, sorted; beyond
    ``limit`` names ``"... and 13 more"``."""
    ordered = sorted(set(names))
    if not ordered:
        return f"no {noun} with data"
    more = f" and {len(ordered) - limit} more" if len(ordered) > limit else ""
    plural = noun if len(ordered) == 1 else f"{noun}s"
    return f"{len(ordered)} {plural}: {', '.join(ordered[:limit])}{more}"


def _count_map(description: str) -> dict[str, Any]:
    return {
        "type": "object",
        "description": description,
        "additionalProperties": {"type": "integer", "minimum": 0},
    }


_NULLABLE_INT = {"type": ["integer", "null"], "minimum": 0}
_REPORT_JSON_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": REPORT_SCHEMA_NAME,
    "description": "What an import converted, skipped and found damaged (docs/importers.md)",
    "type": "object",
    "properties": {
        "source": {"type": "string", "description": "the source file"},
        "format": {"type": "string", "enum": list(FORMATS)},
        "output": {"type": "string", "description": "the MCAP file written"},
        "written": _count_map("MAVLink messages written per message type"),
        "read": _count_map("source records read per source topic or message type"),
        "skipped": {
            "type": "array",
            "items": {
                "type": "object",
                "properties": {
                    "source": {"type": "string"},
                    "count": {"type": "integer", "minimum": 0},
                    "reason": {"type": "string"},
                },
                "required": ["source", "count", "reason"],
            },
        },
        "problems": {
            "type": "array",
            "items": {
                "type": "object",
                "properties": {
                    "offset": {**_NULLABLE_INT, "description": "byte offset in the source"},
                    "length_bytes": _NULLABLE_INT,
                    "reason": {"type": "string"},
                },
                "required": ["offset", "length_bytes", "reason"],
            },
        },
        "warnings": {"type": "array", "items": {"type": "string"}},
        "notes": {"type": "array", "items": {"type": "string"}},
        "time_base": {"type": "string", "description": "how source times became Unix time"},
        "start_unix_ns": {**_NULLABLE_INT, "description": "first message written, Unix ns"},
        "end_unix_ns": {**_NULLABLE_INT, "description": "last message written, Unix ns"},
        "duration_s": {"type": "number", "minimum": 0},
        "source_start_unix_ns": {**_NULLABLE_INT, "description": "first source record, Unix ns"},
        "source_end_unix_ns": {**_NULLABLE_INT, "description": "last source record, Unix ns"},
        "source_duration_s": {"type": "number", "minimum": 0},
    },
    "required": [
        "source",
        "format",
        "output",
        "written",
        "read",
        "skipped",
        "problems",
        "warnings",
        "notes",
        "time_base",
        "start_unix_ns",
        "end_unix_ns",
        "duration_s",
        "source_start_unix_ns",
        "source_end_unix_ns",
        "source_duration_s",
    ],
}


def report_json_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of the :data:`REPORT_TOPIC` message (a fresh copy)."""
    return copy.deepcopy(_REPORT_JSON_SCHEMA)


@dataclass
class ReportBuilder:
    """The mutable side of a report, filled in while an import runs; :meth:`build` freezes it."""

    source: str
    format: str
    output: str
    time_base: str = "not determined"
    read: Counter[str] = field(default_factory=Counter)
    _skipped: dict[tuple[str, str], int] = field(default_factory=dict)
    problems: list[Problem] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    start_unix_ns: int | None = None
    end_unix_ns: int | None = None
    source_start_unix_ns: int | None = None
    source_end_unix_ns: int | None = None
    max_problems: int = 50
    _problems_dropped: int = 0
    identity: dict[str, str] = field(default_factory=dict)
    """The vehicle's identity as the source log states it (:data:`IDENTITY_KEYS`)."""

    def identify(self, key: str, value: object) -> None:
        """The log names the vehicle's ``key``: the first non-empty value is kept (a log of
        several boots repeats its banner)."""
        if key not in IDENTITY_KEYS:
            raise ValueError(f"not an identity key: {key!r}")
        text = "" if value is None else " ".join(str(value).split())  # one line
        if text and key not in self.identity:
            self.identity[key] = text

    def identity_metadata(self) -> dict[str, str]:
        """:attr:`identity` as the imported log's metadata keys (``vehicle_board``...)."""
        return {IDENTITY_METADATA_PREFIX + k: v for k, v in self.identity.items()}

    def skip(self, source: str, reason: str, count: int = 1) -> None:
        key = (source, reason)
        self._skipped[key] = self._skipped.get(key, 0) + count

    def problem(self, offset: int | None, reason: str, length_bytes: int | None = None) -> None:
        """Damage in the source; after :attr:`max_problems` they are only counted."""
        if len(self.problems) < self.max_problems:
            self.problems.append(Problem(offset, length_bytes, reason))
        else:
            self._problems_dropped += 1

    def warn(self, text: str) -> None:
        if text not in self.warnings:
            self.warnings.append(text)

    def note(self, text: str) -> None:
        if text not in self.notes:
            self.notes.append(text)

    def saw_time(self, t_ns: int) -> None:
        """A message was written at ``t_ns`` (Unix ns)."""
        if self.start_unix_ns is None or t_ns < self.start_unix_ns:
            self.start_unix_ns = t_ns
        if self.end_unix_ns is None or t_ns > self.end_unix_ns:
            self.end_unix_ns = t_ns

    def source_span(self, start_ns: int | None, end_ns: int | None) -> None:
        """The time range of the source as a whole (Unix ns; negative values: unknown)."""
        self.source_start_unix_ns = start_ns if start_ns is not None and start_ns >= 0 else None
        self.source_end_unix_ns = end_ns if end_ns is not None and end_ns >= 0 else None

    def build(self, written: Mapping[str, int]) -> ImportReport:
        problems = list(self.problems)
        if self._problems_dropped:
            problems.append(
                Problem(None, None, f"{self._problems_dropped} more problems (not listed)")
            )
        skipped = tuple(
            Skipped(source, count, reason)
            for (source, reason), count in sorted(self._skipped.items())
        )
        return ImportReport(
            source=self.source,
            format=self.format,
            output=self.output,
            written=MappingProxyType(dict(written)),
            read=MappingProxyType(dict(self.read)),
            skipped=skipped,
            problems=tuple(problems),
            warnings=tuple(self.warnings),
            notes=tuple(self.notes),
            time_base=self.time_base,
            start_unix_ns=self.start_unix_ns,
            end_unix_ns=self.end_unix_ns,
            source_start_unix_ns=self.source_start_unix_ns,
            source_end_unix_ns=self.source_end_unix_ns,
        )


class Progress:
    """Hands a caller's ``progress(fraction)`` callback a rising fraction in [0, 1].

    Calls are spaced by at least a 1/200 step, never go backwards, and :meth:`done`
    sends 1.0 once. ``span(lo, hi)`` maps a stage's own 0..1 onto part of the whole.
    """

    def __init__(self, callback: Callable[[float], None] | None) -> None:
        self._callback = callback
        self._last = -1.0
        self._lo, self._hi = 0.0, 1.0

    def span(self, lo: float, hi: float) -> None:
        self._lo, self._hi = lo, hi

    def __call__(self, fraction: float) -> None:
        if self._callback is None:
            return
        value = self._lo + (self._hi - self._lo) * min(1.0, max(0.0, fraction))
        if value >= self._last + 0.005 or (value >= 1.0 > self._last):
            self._last = value
            self._callback(value)

    def done(self) -> None:
        self.span(0.0, 1.0)
        self(1.0)


__all__ = [
    "FORMATS",
    "IDENTITY_KEYS",
    "IDENTITY_METADATA_PREFIX",
    "REPORT_SCHEMA_NAME",
    "REPORT_TOPIC",
    "ImportReport",
    "Problem",
    "Progress",
    "ReportBuilder",
    "Skipped",
    "report_json_schema",
]


def recorded_findings(path: str | Path) -> tuple[list[str], list[str]]:
    """(the damage, the warnings) an import wrote on the imported log's :data:`REPORT_TOPIC`
    (a fallback time base, no rotor speed, a current sensor's unusual scale)."""
    from uav_energy.errors import LogFormatError
    from uav_energy.logfile.reader import LogReader

    problems: list[str] = []
    warnings: list[str] = []
    try:
        with LogReader(path) as reader:
            for _, _, value in reader.json_messages(REPORT_TOPIC):
                if isinstance(value, dict):
                    for p in value.get("problems") or []:
                        where = "" if p.get("offset") is None else f"byte {p['offset']}: "
                        problems.append(f"{where}{p.get('reason', '')}")
                    warnings.extend(str(w) for w in value.get("warnings") or [])
    except LogFormatError:
        pass
    return problems, warnings
