"""Reading a PX4 ULog file: the walk of its message headers (where a damaged or cut file
stops being readable, every topic's count) and the topics pyulog loads, as columns with
their damaged timestamps marked (:mod:`.ulog` converts them)."""

from __future__ import annotations

import contextlib
import io
import math
import os
import struct
from collections import Counter
from collections.abc import Collection, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from uav_energy.errors import InputError
from uav_energy.importers import identity, ulog_mapped
from uav_energy.importers.field_map import FieldMap, Section
from uav_energy.importers.report import Progress, ReportBuilder

ULOG_MAGIC = b"ULog\x01\x12\x35"
TOPICS = (
    "esc_status",
    "battery_status",
    "vehicle_local_position",
    "vehicle_global_position",
    "vehicle_gps_position",
    "home_position",
    "wind_estimate",
    "vehicle_status",
    "position_setpoint_triplet",
    "actuator_outputs",
    "sensor_combined",
)
ALL_INSTANCES = frozenset({"actuator_outputs"})  # topics converted instance by instance
NO_ESC_STATUS = (
    "no esc_status: rotor speed unavailable (rotor speed from actuator_outputs commands)"
)
NO_ROTOR_DATA = "no esc_status and no actuator_outputs: rotor speed unavailable"
NO_ESC_MAPPED_COMMANDS = (
    "no esc_status: rotor speed unavailable (rotor speed from the field map's [commands])"
)
NAN = math.nan
_OUTLIER_US = 10 * 1_000_000
_EDGE_OUTLIER_US = 3600 * 1_000_000


# --- the file's structure ------------------------------------------------------------------


@dataclass
class Structure:
    """What a walk of a ULog's message headers found."""

    start_us: int = 0
    messages: Counter[str] = field(default_factory=Counter)
    """Data messages per topic name (``name`` or ``name[multi_id]`` beyond instance 0)."""
    stopped_at: int | None = None
    """Byte offset where the walk stopped before the end of the file, None if it did not."""
    why: str = ""


_KNOWN_TYPES = frozenset(b"FIMPQBARDLCSO")


def scan_structure(path: str | os.PathLike[str]) -> Structure:
    """Walk the ULog message headers of ``path`` (ULog spec: 16-byte file header, then
    messages of uint16 size, uint8 type, payload), counting data messages per topic."""
    out = Structure()
    names: dict[int, str] = {}
    with open(path, "rb") as f:
        size = os.fstat(f.fileno()).st_size
        head = f.read(16)
        if len(head) < 16 or not head.startswith(ULOG_MAGIC):
            out.stopped_at, out.why = 0, "the ULog file header is cut or damaged"
            return out
        out.start_us = struct.unpack_from("<Q", head, 8)[0]
        pos = 16
        while pos < size:
            hdr = f.read(3)
            if len(hdr) < 3:
                out.stopped_at, out.why = pos, "the file ends inside a message header (cut short)"
                break
            msg_size, msg_type = struct.unpack("<HB", hdr)
            if msg_type not in _KNOWN_TYPES or msg_size == 0:
                out.stopped_at = pos
                out.why = f"damaged message header (type {msg_type:#04x}, size {msg_size})"
                break
            body = f.read(msg_size)
            if len(body) < msg_size:
                out.stopped_at = pos
                out.why = (
                    f"a message of {msg_size} bytes runs past the end of the file "
                    "(cut short, or a damaged header)"
                )
                break
            if msg_type == ord("A") and msg_size > 3:
                multi_id, msg_id = struct.unpack_from("<BH", body)
                name = body[3:].decode("ascii", "replace")
                names[msg_id] = name if multi_id == 0 else f"{name}[{multi_id}]"
            elif msg_type == ord("D") and msg_size >= 2:
                msg_id = struct.unpack_from("<H", body)[0]
                out.messages[names.get(msg_id, f"message id {msg_id}")] += 1
            pos += 3 + msg_size
    return out


# --- reading with pyulog ---------------------------------------------------------------------


class _ProgressFile(io.RawIOBase):
    """A file for pyulog that reports how far it has been read."""

    def __init__(self, f: IO[bytes], size: int, progress: Progress) -> None:
        self._f, self._size, self._progress = f, max(1, size), progress

    def readable(self) -> bool:
        return True

    def seekable(self) -> bool:
        return True

    def read(self, n: int = -1) -> bytes:
        data = self._f.read(n)
        self._progress(self._f.tell() / self._size)
        return data

    def seek(self, offset: int, whence: int = 0) -> int:
        return self._f.seek(offset, whence)

    def tell(self) -> int:
        return self._f.tell()

    def close(self) -> None:  # pyulog closes its file; the caller owns this one
        pass


def _load(path: Path, topics: list[str], progress: Progress) -> tuple[Any, str]:
    """(pyulog ULog of ``topics``, what pyulog printed)."""
    from pyulog import ULog

    printed = io.StringIO()
    with open(path, "rb") as f, contextlib.redirect_stdout(printed):
        log = ULog(_ProgressFile(f, os.fstat(f.fileno()).st_size, progress), topics)
    return log, printed.getvalue()


class Topic:
    """One topic's columns as Python lists; a field the log lacks reads as NaN (reported)."""

    def __init__(
        self, name: str, data: dict[str, Any], report: ReportBuilder, instance: int = 0
    ) -> None:
        self.name = name
        self.instance = instance
        self._data = data
        self._report = report
        self._cache: dict[str, list[Any]] = {}
        self.t_us: list[int] = [int(t) for t in data["timestamp"]]
        self.damaged = _time_outliers(self.t_us)

    def __len__(self) -> int:
        return len(self.t_us)

    def has(self, fieldname: str) -> bool:
        return fieldname in self._data

    def col(self, fieldname: str) -> list[Any]:
        cached = self._cache.get(fieldname)
        if cached is None:
            if fieldname in self._data:
                values = self._data[fieldname]
                cached = values.tolist() if hasattr(values, "tolist") else list(values)
            else:
                self._report.warn(
                    f"{self.name}.{fieldname} is not in this log: sent as unknown (NaN / 0)"
                )
                cached = [NAN] * len(self.t_us)
            self._cache[fieldname] = cached
        return cached


def read_topics(
    src: Path,
    structure: Structure,
    report: ReportBuilder,
    progress: Progress,
    exclude: Collection[str] = (),
) -> tuple[dict[str, Topic], int]:
    """The converted topics (but ``exclude``: a field map's) pyulog could read, and the
    last timestamp it saw (us)."""
    wanted = [t for t in TOPICS if t not in exclude]
    try:
        attempts = [(wanted, *_load(src, wanted, progress))]
    except Exception as exc:  # pyulog raises anything its parsing hits on a damaged file
        report.problem(
            None,
            f"pyulog could not read the topics together ({type(exc).__name__}: "
            f"{str(exc)[:80]}); read one by one",
        )
        attempts = []
        for topic in wanted:
            try:
                attempts.append(([topic], *_load(src, [topic], progress)))
            except Exception as exc2:
                report.problem(None, f"{topic}: pyulog could not read it ({type(exc2).__name__})")
    topics: dict[str, Topic] = {}
    last_us = 0
    first_log = None
    for n, (_, log, printed) in enumerate(attempts):
        last_us = max(last_us, int(log.last_timestamp))
        for line in dict.fromkeys(printed.splitlines()):
            if line.strip():
                report.problem(None, f"pyulog: {line.strip()[:160]}")
        if log.file_corruption:
            report.problem(None, "pyulog found corrupt data and skipped it (it re-synchronises)")
        for data in log.data_list:
            wanted_instance = data.multi_id == 0 or data.name in ALL_INSTANCES
            if wanted_instance and data.name in wanted and "timestamp" in data.data:
                name = data.name if data.multi_id == 0 else f"{data.name}[{data.multi_id}]"
                topics[name] = Topic(name, data.data, report, instance=data.multi_id)
                report.read[name] += len(data.data["timestamp"])
        if n == 0:
            identity.from_ulog_info(getattr(log, "msg_info_dict", {}) or {}, report)
        if n == 0 and log.logged_messages:
            topics["__text__"] = _text_topic(log, report)
            report.read["logged text"] += len(log.logged_messages)
        if n == 0 and getattr(log, "initial_parameters", None):
            first_log = log
    for missing in (t for t in wanted if t not in topics):
        report.skip(missing, "not in this log", 0)
    if "actuator_outputs" in exclude and "esc_status" not in exclude | topics.keys():
        report.warn(NO_ESC_MAPPED_COMMANDS)
    elif "esc_status" not in exclude | topics.keys():
        commands = any(name.startswith("actuator_outputs") for name in topics)
        report.warn(NO_ESC_STATUS if commands else NO_ROTOR_DATA)
    starts = [
        tp.t_us[0] for name, tp in topics.items() if name.partition("[")[0] in TOPICS and len(tp)
    ]
    if first_log is not None and starts:
        # at the first converted message's time, and before it (first in the merge): the
        # parameters say how to read the data (PWM ranges); the log's span stays its topics'
        params = _params_topic(first_log, min(starts), report)
        topics = {"__params__": params, **topics}
        report.read["parameters"] += len(params)
    return topics, last_us


def read_mapped(
    src: Path, fmap: FieldMap, structure: Structure, report: ReportBuilder, progress: Progress
) -> tuple[dict[str, tuple[Topic, Section]], Any]:
    """The field map's topics, checked against the log (:mod:`.ulog_mapped`), keyed
    ``[section] topic`` for the merge; and the pyulog log they came from."""
    ulog_mapped.check_topics(fmap, src, structure.messages)
    names = sorted({section.topic for section in fmap.sections.values()})
    try:
        log, printed = _load(src, names, progress)
    except Exception as exc:  # pyulog raises anything its parsing hits on a damaged file
        raise InputError(
            f"{src}: ulog: pyulog could not read the mapped topics {', '.join(names)} "
            f"({type(exc).__name__}: {str(exc)[:80]})",
            hint="check that this is a whole PX4 ULog (.ulg) file",
        ) from None
    for line in dict.fromkeys(printed.splitlines()):
        if line.strip():
            report.problem(None, f"pyulog: {line.strip()[:160]}")
    datasets = {(d.name, d.multi_id): d for d in log.data_list}
    out: dict[str, tuple[Topic, Section]] = {}
    for section in fmap.sections.values():
        d = datasets.get((section.topic, section.instance))
        if d is None:
            raise InputError(
                f"{src}: ulog: pyulog read no data of the mapped topic {section.topic_name}",
                hint="check that this is a whole PX4 ULog (.ulg) file",
            )
        fields = {f.field_name: f.type_str for f in d.field_data}
        columns = ulog_mapped.columns(fmap, section, fields, d.data)
        tp = Topic(section.topic_name, columns, report, instance=section.instance)
        out[f"{section.where()} {section.topic_name}"] = (tp, section)
    for name, rows in {tp.name: len(tp) for tp, _ in out.values()}.items():
        report.read[name] += rows
    return out, log


def with_mapped(
    topics: dict[str, Topic],
    mapped: dict[str, tuple[Topic, Section]],
    log: Any,
    report: ReportBuilder,
) -> dict[str, Topic]:
    """``topics`` and the mapped ones; the log's parameters first, at the first row's time,
    when no built-in topic brought them."""
    out = {**topics, **{key: tp for key, (tp, _) in mapped.items()}}
    starts = [tp.t_us[0] for tp, _ in mapped.values() if len(tp)]
    if "__params__" not in out and starts and getattr(log, "initial_parameters", None):
        params = _params_topic(log, min(starts), report)
        out = {"__params__": params, **out}
        report.read["parameters"] += len(params)
    return out


def _params_topic(log: Any, start_us: int, report: ReportBuilder) -> Topic:
    """The log's parameters at its start (BAT1_CAPACITY, ...), sent as PARAM_VALUE."""
    items = [
        (str(k), float(v))
        for k, v in log.initial_parameters.items()
        if isinstance(v, int | float) and math.isfinite(v) and 0 < len(str(k)) <= 16
    ]
    data = {
        "timestamp": [start_us] * len(items),
        "name": [k for k, _ in items],
        "value": [v for _, v in items],
    }
    return Topic("parameters", data, report)


def _text_topic(log: Any, report: ReportBuilder) -> Topic:
    msgs = list(log.logged_messages)
    data = {
        "timestamp": [m.timestamp for m in msgs],
        "level": [m.log_level for m in msgs],
        "text": [m.message for m in msgs],
    }
    return Topic("logged text", data, report)


def rows(k: int, topic: Topic) -> Iterator[tuple[int, int, int]]:
    for i, t in enumerate(topic.t_us):
        if i not in topic.damaged:
            yield t, k, i


def _time_outliers(t_us: list[int]) -> frozenset[int]:
    """Rows whose timestamp is a spike (a damaged timestamp; a topic's rows are in time
    order): inside the topic, more than ``_OUTLIER_US`` from both neighbours, which are
    themselves close; at either end, more than an hour from its one neighbour."""
    far, n = _OUTLIER_US, len(t_us)
    bad = set()
    for i in range(1, n - 1):
        before, here, after = t_us[i - 1], t_us[i], t_us[i + 1]
        if abs(here - before) > far and abs(after - here) > far and abs(after - before) <= far:
            bad.add(i)
    if n > 1 and abs(t_us[1] - t_us[0]) > _EDGE_OUTLIER_US:
        bad.add(0)
    if n > 1 and abs(t_us[-1] - t_us[-2]) > _EDGE_OUTLIER_US:
        bad.add(n - 1)
    return frozenset(bad)
