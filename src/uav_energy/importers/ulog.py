"""PX4 ULog (``.ulg``) -> MAVLink 2, read with pyulog.

Topics converted (field by field in ``docs/importers.md``): ``esc_status`` -> ESC_STATUS
and ESC_INFO; ``battery_status`` -> BATTERY_STATUS and SYS_STATUS;
``vehicle_local_position`` -> LOCAL_POSITION_NED; ``vehicle_global_position`` ->
GLOBAL_POSITION_INT; ``vehicle_gps_position`` -> GPS_RAW_INT and SYSTEM_TIME (and
GLOBAL_POSITION_INT when the log has no global position); ``home_position`` ->
HOME_POSITION; ``wind_estimate`` -> WIND_COV; ``vehicle_status`` -> HEARTBEAT;
``actuator_outputs`` (every instance: the motor commands) -> SERVO_OUTPUT_RAW, port = the
instance, as PX4 streams it; the parameters -> PARAM_VALUE; logged text -> STATUSTEXT;
``position_setpoint_triplet`` -> a mission reconstructed as MISSION_ITEM_INT (PX4 logs no
mission topic before v1.10).

Time base: ULog timestamps are microseconds since boot. The offset to Unix time is
``time_utc_usec - timestamp`` of the first GPS sample with a UTC time; without one the
log's times are used as they are (Unix 0 + time since boot), with a warning.

pyulog reads a whole log into memory (it has no streaming interface); only the topics
converted here are loaded. Its complaints (it prints them) go into the report. A file
walk of the message headers (:func:`scan_structure`) finds where a damaged or cut file
stops being readable and counts the messages of every topic, converted or not.
"""

from __future__ import annotations

from pathlib import Path

from uav_energy.errors import InputError
from uav_energy.importers import ulog_mapped
from uav_energy.importers.field_map import FieldMap, Section
from uav_energy.importers.report import Progress, ReportBuilder
from uav_energy.importers.ulog_converter import Converter
from uav_energy.importers.ulog_file import (
    TOPICS,
    Topic,
    read_mapped,
    read_topics,
    scan_structure,
    with_mapped,
)
from uav_energy.mavlink.recorder import FrameRecorder

MONITOR_TOPICS = (
    "sensor_combined",
    "esc_status",
    "battery_status",
    "actuator_outputs",
    "vehicle_local_position",
    "vehicle_global_position",
    "vehicle_gps_position",
)
"""The topics whose messages the monitor uses (rotor speed, battery, motor commands,
position): a log with none of them is refused, unless a field map reads its own topics."""
_NOT_CONVERTED = {
    "actuator_motors": "normalised motor commands (PX4 >= 1.13): not converted; "
    "actuator_outputs, which PX4 streams as SERVO_OUTPUT_RAW, is",
}


# --- conversion --------------------------------------------------------------------------------


def convert(
    src: Path,
    recorder: FrameRecorder,
    report: ReportBuilder,
    progress: Progress,
    field_map: FieldMap | None = None,
) -> None:
    """Convert the PX4 ULog ``src`` (see the module), and the topics ``field_map`` names
    (:mod:`.ulog_mapped`)."""
    try:
        import pyulog  # noqa: F401
    except ImportError:
        raise InputError(
            f"{src}: ulog: reading PX4 ULog needs the pyulog package",
            hint="pip install pyulog",
        ) from None
    structure = scan_structure(src)
    if structure.stopped_at is not None:
        report.problem(
            structure.stopped_at,
            f"{structure.why}; data after this point is lost unless pyulog re-synchronised",
        )
    mapped: dict[str, tuple[Topic, Section]] = {}
    replaced: dict[str, str] = {}
    if field_map is not None:
        progress.span(0.0, 0.3)
        mapped, mapped_log = read_mapped(src, field_map, structure, report, progress)
        replaced = ulog_mapped.replaced_topics(field_map)
    progress.span(0.3 if mapped else 0.0, 0.6)
    topics, last_us = read_topics(src, structure, report, progress, exclude=replaced)
    progress.span(0.6, 1.0)
    if not topics and not structure.messages:
        raise InputError(
            f"{src}: ulog: byte {structure.stopped_at or 0}: no data message could be read"
            f" ({structure.why or 'the log holds no data'})",
            hint="check that this is a PX4 ULog (.ulg) file",
        )
    held = {name.partition("[")[0] for name in [*structure.messages, *topics]}
    if not mapped and not held & set(MONITOR_TOPICS):
        raise ulog_mapped.refusal(src, MONITOR_TOPICS, structure.messages)
    if field_map is not None:
        last_us = max(last_us, int(mapped_log.last_timestamp))
        topics = with_mapped(topics, mapped, mapped_log, report)
        report.note(ulog_mapped.describe(field_map))
    mapped_names = {tp.name for tp, _ in mapped.values()}
    for name, count in sorted(structure.messages.items()):
        if name not in topics and name not in mapped_names:
            base = name.partition("[")[0]
            if base in replaced:
                reason = f"replaced by the field map's [{replaced[base]}]"
            elif base in _NOT_CONVERTED:
                reason = _NOT_CONVERTED[base]
            elif base in TOPICS and base != name:
                reason = "only instance 0 is converted"
            elif base in TOPICS:
                reason = "could not be read (damaged)"
            else:
                reason = "no MAVLink mapping in the importer"
            report.skip(name, reason, count)
    converter = Converter(src, topics, recorder, report, progress)
    if field_map is not None:
        messages = ulog_mapped.MappedMessages(field_map, converter.emit)
        converter.handlers.update({k: messages.handler(sec) for k, (_, sec) in mapped.items()})
        converter.global_from_gps = "vehicle_global_position" not in replaced
    offset_us = converter.offset_us
    report.source_span(
        (structure.start_us + offset_us) * 1000,
        (max(last_us, structure.start_us) + offset_us) * 1000,
    )
    converter.run()
    if not recorder.written:
        damage = f"; {structure.why}" if structure.why else ""
        raise InputError(
            f"{src}: ulog: byte {structure.stopped_at or 0}: none of the topics converted "
            f"({', '.join(TOPICS)}) could be read{damage}",
            hint="check that this is a PX4 ULog (.ulg) file",
        )
