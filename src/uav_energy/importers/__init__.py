"""Convert the logs users already have into the project's MCAP log (``docs/importers.md``).

:func:`import_log` reads a MAVLink telemetry log (``.tlog``), an ArduPilot DataFlash log
(``.bin``), a PX4 ULog (``.ulg``) or a Betaflight blackbox log (``.bbl``, ``.bfl``, ``.txt``;
one flight of it, ``flight``), chosen by the file's first bytes (the extension only when
they say nothing), and writes what the simulator's recordings hold: MAVLink 2 frames
on ``/mavlink/raw`` with their decoded JSON, at the log's own times as Unix-epoch ns, so
replay and decode read an import like any other log. The file's ``uav_energy`` metadata
names the source file and format, and one JSON message on ``/import/report`` says what was
converted, skipped and found damaged (the :class:`ImportReport` returned).

A damaged or truncated source converts as far as it can be read; the problems go into the
report. :class:`~uav_energy.errors.InputError` is raised only when nothing at all could be
read (the output file is then removed), or when the source or output cannot be opened.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from uav_energy.errors import InputError
from uav_energy.importers import betaflight, dataflash, tlog, ulog
from uav_energy.importers.field_map import FieldMap, load_field_map
from uav_energy.importers.report import (
    FORMATS,
    REPORT_SCHEMA_NAME,
    REPORT_TOPIC,
    ImportReport,
    Problem,
    Progress,
    ReportBuilder,
    Skipped,
    report_json_schema,
)
from uav_energy.logfile import LogWriter
from uav_energy.mavlink.recorder import FrameRecorder
from uav_energy.outputs import PendingFile, check_outputs

ULOG_MAGIC = b"ULog\x01\x12\x35"
DATAFLASH_MAGIC = b"\xa3\x95"
BLACKBOX_MAGIC = betaflight.BLACKBOX_MAGIC
_MAVLINK_MAGICS = (0xFD, 0xFE)
_EXTENSIONS = {
    ".tlog": "tlog",
    ".bin": "dataflash",
    ".ulg": "ulog",
    ".bbl": "betaflight",
    ".bfl": "betaflight",
}
_CONVERTERS = {"tlog": tlog.convert, "dataflash": dataflash.convert, "ulog": ulog.convert}
ACCEPTED = (
    "PX4 ULog (.ulg, starts with 'ULog' 01 12 35), ArduPilot DataFlash (.bin, starts with "
    "A3 95), MAVLink telemetry log (.tlog: records of an 8-byte big-endian Unix time in us "
    "and a MAVLink frame), Betaflight blackbox log (.bbl, .bfl, .txt: starts with "
    "'H Product:Blackbox flight data recorder by Nicholas Sherlock')"
)


def detect_format(path: str | os.PathLike[str]) -> tuple[str, str]:
    """(format, how it was recognised: ``"magic bytes"`` or ``"extension"``).

    Raises :class:`InputError` for a file that cannot be read, is empty, or is none of
    the four formats. A ``.txt`` file is a blackbox log only by its first bytes.
    """
    name = os.fspath(path)
    try:
        with open(name, "rb") as f:
            head = f.read(len(BLACKBOX_MAGIC))
    except OSError as exc:
        raise InputError(f"{name}: cannot read the log: {exc.strerror}") from None
    if not head:
        raise InputError(f"{name}: the file is empty; accepted formats: {ACCEPTED}")
    if head.startswith(ULOG_MAGIC):
        return "ulog", "magic bytes"
    if head.startswith(DATAFLASH_MAGIC):
        return "dataflash", "magic bytes"
    if head.startswith(BLACKBOX_MAGIC):
        return "betaflight", "magic bytes"
    if len(head) > 8 and head[8] in _MAVLINK_MAGICS:
        return "tlog", "magic bytes"
    by_name = _EXTENSIONS.get(Path(name).suffix.lower())
    if by_name is not None:
        return by_name, "extension"
    raise InputError(
        f"{name}: byte 0: not a log format the importer reads (it starts with "
        f"{head[:9].hex(' ')}); accepted formats: {ACCEPTED}",
        hint="convert other formats to one of these first (e.g. MAVProxy writes .tlog)",
    )


def import_log(
    src_path: str | os.PathLike[str],
    out_path: str | os.PathLike[str],
    *,
    progress: Callable[[float], None] | None = None,
    flight: int | None = None,
    field_map: FieldMap | str | os.PathLike[str] | None = None,
) -> ImportReport:
    """Convert ``src_path`` into the MCAP log ``out_path`` (replaced once complete; never
    the source itself); see the module.

    ``progress`` is called with the fraction done, rising from 0 to 1. ``flight`` (1-based)
    picks one of the flights of a Betaflight blackbox file (None: the longest); the other
    formats hold one flight, so only 1 (or None) is accepted for them. ``field_map`` (a
    :class:`FieldMap` or the path of its TOML file) reads a ULog's own topics
    (``docs/importers.md``, "Field maps"); it is an input, never written.
    """
    src, out = Path(src_path), Path(out_path)
    kind, how = detect_format(src)
    fmap = None
    if field_map is not None:
        fmap = field_map if isinstance(field_map, FieldMap) else load_field_map(field_map)
        if kind != "ulog":
            raise InputError(
                f"{src}: a field map reads a ULog's topics; this is a {kind} log, which the "
                f"importer reads without one",
                hint="give --field-map only with a PX4 ULog (.ulg)",
            )
    if flight is not None and kind != "betaflight" and flight != 1:
        raise InputError(
            f"{src}: there is no flight {flight}: a {kind} log holds one flight",
            hint="--flight picks one of the flights of a Betaflight blackbox file",
        )
    check_outputs({"output": out}, [src, None if fmap is None else fmap.path])
    report = ReportBuilder(source=str(src), format=kind, output=str(out))
    if how == "extension":
        report.warn(
            f"the file does not start with the {kind} magic bytes; read as {kind} because "
            f"of its extension {src.suffix!r}"
        )
    metadata = {
        "import_source_file": src.name,
        "import_source_path": str(src.resolve()),
        "import_source_bytes": str(src.stat().st_size),
        "import_format": kind,
        "import_detected_by": how,
    }
    if fmap is not None:
        metadata["import_field_map"] = str(fmap.path.resolve())
    steps = Progress(progress)
    pending = PendingFile(out)  # written beside, renamed into place once complete
    try:
        writer = LogWriter(pending.partial, source=f"import:{kind}:{src.name}", metadata=metadata)
    except OSError as exc:
        pending.discard()
        raise InputError(f"{out}: cannot write the converted log: {exc.strerror}") from None
    try:
        with pending, writer:
            recorder = FrameRecorder(writer)
            if kind == "betaflight":
                betaflight.convert(src, recorder, report, steps, flight=flight)
            elif kind == "ulog":
                ulog.convert(src, recorder, report, steps, field_map=fmap)
            else:
                _CONVERTERS[kind](src, recorder, report, steps)
            for why, count in recorder.failed.items():
                kind_name, _, reason = why.partition(": ")
                report.skip(kind_name, f"not written: {reason}", count)
            writer.add_metadata(report.identity_metadata())
            result = report.build(recorder.written)
            t_ns = result.end_unix_ns or result.start_unix_ns or 0
            writer.write_json(
                REPORT_TOPIC,
                REPORT_SCHEMA_NAME,
                report_json_schema(),
                result.to_json(),
                t_ns,
                publish_time_ns=t_ns,
            )
    except InputError:
        pending.discard()  # nothing readable: no output (an older file there is kept)
        raise
    steps.done()
    return result


__all__ = [
    "ACCEPTED",
    "BLACKBOX_MAGIC",
    "DATAFLASH_MAGIC",
    "FORMATS",
    "REPORT_SCHEMA_NAME",
    "REPORT_TOPIC",
    "ULOG_MAGIC",
    "FieldMap",
    "ImportReport",
    "Problem",
    "Skipped",
    "detect_format",
    "import_log",
    "load_field_map",
    "report_json_schema",
]
