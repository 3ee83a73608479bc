"""MAVLink telemetry logs (``.tlog``, as QGroundControl and MAVProxy write them).

A tlog is already MAVLink: each record is an 8-byte big-endian timestamp (microseconds
since the Unix epoch, when the ground station received the frame) and one MAVLink 1 or 2
frame. The frames are copied as they are, byte for byte (their own system, component,
sequence number and signature), with ``log_time`` = the record's timestamp in ns. A frame
that fails its CRC is counted and not written; a frame of a message id the dialect does
not know is written to ``/mavlink/raw`` only (it cannot be checked or decoded); bytes
between records and a record cut short at the end are reported with their offsets.
"""

from __future__ import annotations

import os
from pathlib import Path

from uav_energy.errors import InputError
from uav_energy.importers.report import Progress, ReportBuilder
from uav_energy.mavlink.recorder import FrameRecorder
from uav_energy.mavlink.tlog_reader import TlogDamage, read_tlog

_MAX_LOG_TIME_NS = 2**64 - 1


def convert(src: Path, recorder: FrameRecorder, report: ReportBuilder, progress: Progress) -> None:
    """Copy the frames of ``src`` into the recorder's log (see the module)."""
    size = os.path.getsize(src)
    report.time_base = "the tlog's own record timestamps (Unix-epoch us, ground-station clock)"
    frames = 0
    first_problem: TlogDamage | None = None
    for item in read_tlog(src):
        if isinstance(item, TlogDamage):
            first_problem = first_problem or item
            _damage(item, report)
            continue
        progress(item.offset / size)
        kind = "RAW" if item.message is None else item.message.get_type()
        report.read[kind] += 1
        t_ns = item.time_unix_us * 1000
        if t_ns > _MAX_LOG_TIME_NS:
            report.skip(kind, "its timestamp is beyond the year 2554 (damaged)")
            continue
        recorder.copy(item.frame, item.message, t_ns)
        report.saw_time(t_ns)
        frames += 1
    if report.read.get("RAW"):
        report.note(
            f"{report.read['RAW']} frames have a message id the dialect does not know: "
            "they are kept on /mavlink/raw but not decoded (their CRC cannot be checked)"
        )
    if frames == 0:
        where = first_problem.offset if first_problem else 0
        why = first_problem.reason if first_problem else "no record"
        raise InputError(
            f"{src}: tlog: byte {where}: no MAVLink record could be read ({why})",
            hint="a tlog holds records of an 8-byte big-endian Unix time in us and a MAVLink frame",
        )


def _damage(item: TlogDamage, report: ReportBuilder) -> None:
    if item.kind == "crc":
        report.skip("frame", "fails its CRC or does not decode (damaged): not written")
        report.problem(
            item.offset, f"a record whose frame is damaged: {item.reason}", item.length_bytes
        )
    elif item.kind == "truncated":
        report.problem(item.offset, f"truncated last record: {item.reason}", item.length_bytes)
    else:
        report.problem(item.offset, f"skipped: {item.reason}", item.length_bytes)
