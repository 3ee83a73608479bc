"""Betaflight / Cleanflight blackbox logs (``.bbl``, ``.bfl``, ``.txt``) -> MAVLink 2, read
with orangebox.

orangebox (PyPI, GPLv3) is an optional dependency, the ``betaflight`` extra; this is the one
module that imports it, and only when a blackbox log is imported. Without it the import
fails in one line naming the extra.

A blackbox file holds one log per arming ("flight"): each starts with the header line
:data:`BLACKBOX_MAGIC`. One flight is converted: ``flight`` (1-based), by default the
longest. What is read of it becomes a :class:`~uav_energy.importers.blackbox_flight.BlackboxFlight`
(SI columns), which :mod:`~uav_energy.importers.blackbox_mavlink` turns into MAVLink.

orangebox reads a log's frame data into memory and decodes it frame by frame; a log that
stops without its end marker (cut short, power lost) or whose frames are damaged converts
as far as orangebox got, and the report says where it stopped. orangebox's own log
messages go into the report, not onto the terminal.
"""

from __future__ import annotations

import logging
import os
from collections import Counter
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from uav_energy.errors import InputError
from uav_energy.importers import identity
from uav_energy.importers.blackbox_flight import flight_columns
from uav_energy.importers.blackbox_mavlink import write_flight
from uav_energy.importers.report import Progress, ReportBuilder
from uav_energy.mavlink.recorder import FrameRecorder

BLACKBOX_MAGIC = b"H Product:Blackbox flight data recorder by Nicholas Sherlock"
EXTRA_HINT = "pip install 'uav-energy[betaflight]'"
_KEPT_FIELDS = ("time", "vbatLatest", "amperageLatest", "flightModeFlags")
_KEPT_PREFIXES = ("eRPM[", "motor[", "GPS_")
_PROGRESS_EVERY = 2048
_UNUSED = {
    "rcCommand": "RC commands (rcCommand[3]: throttle, 1000-2000): not sent; the motor "
    "commands are (SERVO_OUTPUT_RAW)",
    "setpoint": "rate and throttle setpoints: not sent; the motor commands are",
}


@dataclass(frozen=True)
class ParsedLog:
    """What orangebox read of one log (flight) of a blackbox file.

    ``rows`` hold the values of ``columns`` per main (I/P) frame, slow and GPS fields as
    orangebox merges them in (``""`` before the first such frame); ``fields`` are all the
    main, slow and GPS fields the log defines. ``stopped`` says why reading ended before the
    log's end marker ("" if it ended there), at byte ``stopped_at`` of the file."""

    number: int
    headers: Mapping[str, Any]
    fields: tuple[str, ...]
    columns: tuple[str, ...]
    rows: tuple[tuple[Any, ...], ...]
    events: Mapping[str, int]
    disarm_reason: int | None
    stopped: str
    stopped_at: int | None
    invalid_frames: int
    library_messages: Mapping[str, int]

    @property
    def duration_s(self) -> float:
        if len(self.rows) < 2 or "time" not in self.columns:
            return 0.0
        k = self.columns.index("time")
        return (self.rows[-1][k] - self.rows[0][k]) / 1e6


def _orangebox() -> Any:
    try:
        import orangebox
    except ImportError:
        return None
    return orangebox


def convert(
    src: Path,
    recorder: FrameRecorder,
    report: ReportBuilder,
    progress: Progress,
    *,
    flight: int | None = None,
) -> None:
    """Convert flight ``flight`` (None: the longest) of the blackbox log ``src``."""
    if _orangebox() is None:
        raise InputError(
            f"{src}: betaflight: reading Betaflight blackbox logs needs the optional "
            "orangebox package (GPLv3), which is not installed",
            hint=EXTRA_HINT,
        )
    progress.span(0.0, 0.8)
    log, others, count = select_flight(src, flight, progress)
    progress.span(0.8, 1.0)
    _report_reading(log, others, count, flight, report)
    identity.from_blackbox_headers(log.headers, report)
    data = flight_columns(log.number, log.headers, log.columns, log.rows, report)
    if data is None:
        raise InputError(
            f"{src}: betaflight: flight {log.number}: no frame with a time could be read"
            + (f" ({log.stopped})" if log.stopped else ""),
            hint="check that this is a Betaflight blackbox log (.bbl, .bfl)",
        )
    write_flight(data, log.disarm_reason, recorder, report, progress)


def select_flight(
    src: Path, flight: int | None, progress: Progress
) -> tuple[ParsedLog, list[ParsedLog], int]:
    """(the flight to convert, the others read to choose it: none if ``flight`` was given,
    how many flights the file holds).

    Raises :class:`InputError` for a ``flight`` the file does not hold (naming how many it
    holds and their durations) and when no flight has a frame."""
    starts = log_starts(src)
    size = max(1, os.path.getsize(src))
    bounds = [*starts, size]

    def part(k: int) -> Callable[[float], None]:
        lo, hi = bounds[k - 1] / size, bounds[k] / size
        return lambda f: progress(lo + (hi - lo) * f)

    count = len(starts)
    if flight is not None:
        if not 1 <= flight <= count:
            logs = [parse_log(src, k, keep=False) for k in range(1, count + 1)]
            raise InputError(
                f"{src}: betaflight: there is no flight {flight}: the file holds {count} "
                f"flight{'s' if count != 1 else ''} ({_durations(logs)})",
                hint=f"give --flight 1 to {count}" if count > 1 else "leave out --flight",
            )
        log = parse_log(src, flight, on_progress=part(flight))
        if not _usable(log):
            raise InputError(
                f"{src}: betaflight: byte {log.stopped_at or 0}: flight {flight}: no usable "
                f"frames ({_unreadable(log)})",
                hint="check that this is a Betaflight blackbox log (.bbl, .bfl)",
            )
        return log, [], count
    best: int | None = None  # where the longest so far is in ``seen``, its frames kept
    seen: list[ParsedLog] = []
    for k in range(1, count + 1):
        log = parse_log(src, k, on_progress=part(k))
        if _usable(log) and (best is None or log.duration_s > seen[best].duration_s):
            if best is not None:
                seen[best] = _without_rows(seen[best])
            best = len(seen)
            seen.append(log)
        else:
            seen.append(_without_rows(log))
    if best is None:
        where = next((g.stopped_at for g in seen if g.stopped_at is not None), 0)
        raise InputError(
            f"{src}: betaflight: byte {where}: no flight could be read ("
            + "; ".join(f"flight {g.number}: {_unreadable(g)}" for g in seen)
            + ")",
            hint="check that this is a Betaflight blackbox log (.bbl, .bfl)",
        )
    return seen[best], seen[:best] + seen[best + 1 :], count


MIN_FRAMES = 20
MAX_FLIGHT_S = 86_400.0


def _usable(log: ParsedLog) -> bool:
    """A flight worth converting: at least ``MIN_FRAMES`` frames over a positive span of
    less than a day (a header followed by garbage parses as a few frames of nonsense)."""
    return len(log.rows) >= MIN_FRAMES and 0.0 < log.duration_s < MAX_FLIGHT_S


def _unreadable(log: ParsedLog) -> str:
    """Why a log gave no frame."""
    if not log.fields:
        why = "its header defines no frame fields (cut short or damaged)"
        return f"{why}; {log.stopped}" if log.stopped and "header" in log.stopped else why
    if log.rows:
        return (
            f"{len(log.rows)} frame{'s' if len(log.rows) != 1 else ''} over "
            f"{log.duration_s:.3g} s: no flight (garbage after the header?)"
        )
    return "none of its frames could be decoded" + (f"; {log.stopped}" if log.stopped else "")


def _without_rows(log: ParsedLog) -> ParsedLog:
    """The log's summary, its frames dropped (the duration is kept in ``rows``' ends)."""
    return replace(log, rows=log.rows[:1] + log.rows[-1:] if log.rows else ())


def _durations(logs: list[ParsedLog]) -> str:
    return ", ".join(
        f"{g.number}: {g.duration_s:.1f} s" if g.rows else f"{g.number}: unreadable" for g in logs
    )


def log_starts(src: Path) -> list[int]:
    """Byte offsets of the logs (flights) in ``src``: where its first line appears again."""
    orangebox = _orangebox()
    try:
        with _library_log():
            reader = orangebox.reader.Reader(str(src))
    except OSError as exc:
        raise InputError(f"{src}: cannot read the log: {exc.strerror}") from None
    return list(reader.log_pointers) or [0]


def parse_log(
    src: Path,
    number: int,
    *,
    keep: bool = True,
    on_progress: Callable[[float], None] | None = None,
) -> ParsedLog:
    """Read log ``number`` (1-based) of ``src`` with orangebox; never raises for damage."""
    orangebox = _orangebox()
    rows: list[tuple[Any, ...]] = []
    headers: dict[str, Any] = {}
    fields: list[str] = []
    columns: tuple[str, ...] = ()
    events: Counter[str] = Counter()
    disarm: int | None = None
    stopped, stopped_at, invalid = "", None, 0
    with _library_log() as messages:
        parser = None
        try:
            reader = orangebox.reader.Reader(str(src), number)
            parser = orangebox.Parser(reader)
            headers = parser.headers
            fields = parser.field_names
            columns = tuple(n for n in fields if n in _KEPT_FIELDS or n.startswith(_KEPT_PREFIXES))
            picks = [fields.index(n) for n in columns]
            time_at = fields.index("time") if "time" in fields else None
            size = max(1, len(reader))
            for n, frame in enumerate(parser.frames()):
                data = frame.data
                if time_at is None or not isinstance(data[time_at], int):
                    continue
                if keep or not rows:
                    rows.append(tuple(data[j] for j in picks))
                else:
                    rows[1:] = [tuple(data[j] for j in picks)]
                if on_progress is not None and n % _PROGRESS_EVERY == 0:
                    on_progress(reader.tell() / size)
        except Exception as exc:  # orangebox raises anything its decoding hits on damage
            at_end = parser is not None and parser.reader.tell() >= len(parser.reader)
            stopped = _why(exc, at_end)
            stopped_at = _file_offset(src, number, parser)
        if parser is not None:
            for event in parser.events:
                events[event.type.name] += 1
                if event.type.name == "DISARM" and isinstance(event.data, dict):
                    disarm = event.data.get("reason")
            ctx = getattr(parser, "_ctx", None)
            invalid = int(getattr(ctx, "invalid_frame_count", 0) or 0)
    return ParsedLog(
        number=number,
        headers=headers,
        fields=tuple(fields),
        columns=columns,
        rows=tuple(rows),
        events=dict(events),
        disarm_reason=disarm if isinstance(disarm, int) else None,
        stopped=stopped,
        stopped_at=stopped_at,
        invalid_frames=invalid,
        library_messages=dict(messages),
    )


def _why(exc: Exception, at_end: bool) -> str:
    text = " ".join(str(exc).split())[:120]
    if isinstance(exc, RuntimeError) and text.startswith("Unexpected end of log"):
        return "the log ends without its end marker (cut short, or power lost while logging)"
    if at_end:
        return "the file ends inside a frame (cut short)"
    name = type(exc).__name__
    if name == "InvalidHeaderException":
        return f"damaged header ({text})"
    return f"orangebox stopped: {name}: {text}" if text else f"orangebox stopped: {name}"


def _file_offset(src: Path, number: int, parser: Any) -> int | None:
    """Where in the file orangebox stopped (the log's start, its header, the frame data read)."""
    if parser is None:
        return None
    reader = parser.reader
    try:
        start = reader.log_pointers[number - 1]
        return int(start + getattr(reader, "_header_size", 0) + reader.tell())
    except (IndexError, AttributeError, TypeError):
        return None


@contextmanager
def _library_log() -> Iterator[Counter[str]]:
    """orangebox's warnings, counted by text, instead of printed on stderr."""
    messages: Counter[str] = Counter()

    class _Collect(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            messages[" ".join(record.getMessage().split())[:160]] += 1

    logger = logging.getLogger("orangebox")
    handler = _Collect(logging.WARNING)
    propagate = logger.propagate
    logger.addHandler(handler)
    logger.propagate = False
    try:
        yield messages
    finally:
        logger.removeHandler(handler)
        logger.propagate = propagate


def _report_reading(
    log: ParsedLog, others: list[ParsedLog], count: int, flight: int | None, report: ReportBuilder
) -> None:
    """What was read: the frames, the events, the other flights, where reading stopped."""
    report.read["main frames (I, P)"] += len(log.rows)
    for name, n in sorted(log.events.items()):
        report.read[f"event {name}"] += n
    how = "chosen with --flight" if flight is not None else "the longest"
    listing = _durations(sorted([log, *others], key=lambda g: g.number))
    report.note(
        f"flight {log.number} of the {count} in the file ({how}), {log.duration_s:.1f} s"
        + (f"; flights: {listing}" if others else "")
    )
    for g in others:
        report.skip(f"flight {g.number}", f"not imported ({_durations([g])})", 0)
    if flight is not None and count > 1:
        report.skip("other flights", f"not imported: only flight {flight} was read", 0)
    if log.stopped:
        report.problem(
            log.stopped_at, f"flight {log.number}: {log.stopped}; the frames before it were read"
        )
    if log.invalid_frames:
        report.skip("main frames (I, P)", "damaged: dropped by orangebox", log.invalid_frames)
    for text, count in sorted(log.library_messages.items()):
        report.problem(None, f"orangebox: {text}" + (f" ({count} times)" if count > 1 else ""))
    used = set(log.columns)
    groups: Counter[str] = Counter()
    for name in log.fields:
        if name not in used:
            groups[name.partition("[")[0]] += 1
    for base in sorted(groups):
        name = f"{base}[..]" if groups[base] > 1 else base
        report.skip(name, _UNUSED.get(base, "no MAVLink mapping in the importer"), len(log.rows))


__all__ = [
    "BLACKBOX_MAGIC",
    "EXTRA_HINT",
    "ParsedLog",
    "convert",
    "log_starts",
    "parse_log",
    "select_flight",
]
