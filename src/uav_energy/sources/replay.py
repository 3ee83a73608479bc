"""Replay a recorded log (the project's MCAP format) as the same samples a live link gives.

Reads the raw MAVLink channel when the log has it (the wire bytes), else rebuilds messages
from the decoded JSON topics. ``speed`` > 0 paces the replay at that multiple of real time
(source time), 0 = as fast as possible. Damage to the file ends the replay with the reader's
LogFormatError after everything readable was replayed.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from uav_energy.errors import InputError, LogFormatError
from uav_energy.logfile import format as fmt
from uav_energy.logfile.reader import LogReader
from uav_energy.mavlink.decode import Decoder
from uav_energy.mavlink.fastpath import decode_frame
from uav_energy.mavlink.frames import FrameParser
from uav_energy.samples import Sample

RAW_TOPIC = fmt.RAW_TOPIC  # the log format defines it, once


class ReplayItem:
    """One received or recorded message: its time (source, Unix ns), the wire frame (None
    when rebuilt from JSON), the pymavlink message and the samples decoded from it.

    A replay of the high-rate rotor messages decodes their samples straight from the frame
    (:meth:`Decoder.decode_wire`); their message object is built only if something asks for
    :attr:`msg` (a copy of the input into an export)."""

    __slots__ = ("_msg", "frame", "samples", "time_ns")

    def __init__(self, time_ns: int, frame: bytes | None, msg: Any, samples: list[Sample]) -> None:
        self.time_ns = time_ns
        self.frame = frame
        self._msg = msg
        self.samples = samples

    @property
    def msg(self) -> Any:
        if self._msg is None and self.frame is not None:
            self._msg = decode_frame(self.frame)
        return self._msg

    def __repr__(self) -> str:
        return f"ReplayItem(time_ns={self.time_ns}, msg={self._msg}, samples={self.samples})"


def check_window(path: Path, start_s: float | None, end_s: float | None, duration_s: float) -> None:
    """Refuse a replay window that holds nothing: a start at or past the log's end, an
    end not after the start (seconds since the log's first message)."""
    if start_s is not None and start_s > 0 and start_s >= duration_s:
        raise InputError(
            f"{path}: --start {start_s:g} s is past the end: the log ends at {duration_s:.1f} s",
            hint="give a start within the log",
        )
    if end_s is not None and end_s <= (start_s or 0.0):
        raise InputError(
            f"--end {end_s:g} s is not after --start {start_s or 0.0:g} s: the window is empty"
        )


def _system_of(frame: bytes) -> int | None:
    """The sender's system id in a wire frame's header (MAVLink 2 or 1)."""
    if frame[:1] == b"\xfd" and len(frame) > 5:
        return frame[5]
    if frame[:1] == b"\xfe" and len(frame) > 3:
        return frame[3]
    return None


def log_systems(reader: LogReader, wanted: int | None = None) -> frozenset[int] | None:
    """The system ids the log's raw frames come from, read from their headers alone (a
    pass over the frames without decoding them: about a twentieth of a replay's time).
    With ``wanted``, the pass stops at its first frame (the set then holds what was seen
    up to it). None when it cannot be known so cheaply: a log without the raw channel
    (its decoded JSON topics would have to be parsed whole) or a damaged one."""
    if not any(t.topic == RAW_TOPIC and t.message_count for t in reader.summary().topics):
        return None
    seen: set[int] = set()
    try:
        for _, frame in reader.frames():
            sid = _system_of(frame)
            if sid is not None and sid not in seen:
                seen.add(sid)
                if sid == wanted:
                    break
    except LogFormatError:
        return None  # the replay reports the damage, after what could be read
    return frozenset(seen)


def check_system(name: str | Path, reader: LogReader, system_id: int | None) -> bool:
    """Refuse a ``--sysid`` the log holds no frame from, before any replay; True when the
    log was seen to hold it, False when that cannot be known cheaply (see
    :func:`log_systems`)."""
    if system_id is None:
        return True
    systems = log_systems(reader, system_id)
    if systems is None:
        return False
    if system_id not in systems:
        which = ", ".join(str(s) for s in sorted(systems)) or "none"
        raise InputError(
            f"{name}: no messages from system {system_id}; the log has systems {which}",
            hint="give --sysid one of them, or leave it out to follow the first vehicle",
        )
    return True


class ReplaySource:
    def __init__(
        self,
        path: str | Path,
        *,
        decoder: Decoder | None = None,
        start_s: float | None = None,
        end_s: float | None = None,
        speed: float = 0.0,
        sleep: Callable[[float], None] = time.sleep,
        stop: Any = None,
        name: str | None = None,
    ) -> None:
        self.path = Path(path)
        self.decoder = decoder or Decoder()
        self.parser = FrameParser()
        self.start_s = start_s
        self.end_s = end_s
        self.speed = speed
        # a paced replay waits on ``stop`` (an event), so a signal ends the wait at once
        self._sleep = sleep if stop is None else stop.wait
        self.reader = LogReader(self.path)
        self.summary = self.reader.summary()
        self.frames_read = 0
        try:
            check_window(Path(name) if name else self.path, start_s, end_s, self.duration_s)
        except InputError:
            self.reader.close()
            raise

    @property
    def duration_s(self) -> float:
        """From the log's first message to its last."""
        t0, t1 = self.summary.start_log_time_ns, self.summary.end_log_time_ns
        return 0.0 if t0 is None or t1 is None else (t1 - t0) / 1e9

    def _window(self) -> tuple[int | None, int | None]:
        t0 = self.summary.start_log_time_ns
        start = None if self.start_s is None or t0 is None else t0 + int(self.start_s * 1e9)
        end = None if self.end_s is None or t0 is None else t0 + int(self.end_s * 1e9)
        return start, end

    @property
    def has_raw(self) -> bool:
        return any(t.topic == RAW_TOPIC and t.message_count for t in self.summary.topics)

    def __iter__(self) -> Iterator[ReplayItem]:
        start, end = self._window()
        wall0 = time.monotonic()
        first: int | None = None
        if self.has_raw:
            for t, frame in self.reader.frames(start_ns=start, end_ns=end):
                self.frames_read += 1
                if first is None:
                    first = t
                self._pace(wall0, first, t)
                direct = self.parser.direct_samples(frame, t, self.decoder)
                if direct is not None:
                    yield ReplayItem(t, frame, None, direct)
                    continue
                for msg in self.parser.parse(frame):
                    yield ReplayItem(t, frame, msg, self.decoder.decode(msg, t))
        else:
            topics = [t.topic for t in self.summary.topics if t.topic.startswith("/mavlink/")]
            for _topic, t, payload in self.reader.json_messages(
                topics=topics, start_ns=start, end_ns=end
            ):
                self.frames_read += 1
                if first is None:
                    first = t
                self._pace(wall0, first, t)
                msg = self.parser.from_json(payload)
                if msg is not None:
                    yield ReplayItem(t, None, msg, self.decoder.decode(msg, t))

    def _pace(self, wall0: float, first_ns: int, t_ns: int) -> None:
        if self.speed <= 0:
            return
        target = (t_ns - first_ns) / 1e9 / self.speed
        ahead = target - (time.monotonic() - wall0)
        if ahead > 0:
            self._sleep(ahead)

    def close(self) -> None:
        self.reader.close()
