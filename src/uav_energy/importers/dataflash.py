"""ArduPilot DataFlash logs (``.bin``) -> MAVLink 2, read with pymavlink's DFReader.

Messages converted (field by field in ``docs/importers.md``): ``BAT``/``BAT2`` (and
``CURR``, their name before ArduCopter 3.6) -> BATTERY_STATUS (+ SYS_STATUS for the first
battery); ``POS`` -> GLOBAL_POSITION_INT;
``GPS`` -> GPS_RAW_INT and SYSTEM_TIME (and GLOBAL_POSITION_INT until the first ``POS``);
``CMD`` -> MISSION_ITEM_INT (``CNum`` 0 is home); ``ORGN`` -> HOME_POSITION (type 1) and
GPS_GLOBAL_ORIGIN (type 0), else home from ``CMD`` 0; ``MODE`` (+ ``EV`` arm/disarm) ->
HEARTBEAT at 1 Hz of log time; ``ESC``/``ESC1``..``ESC8`` -> ESC_TELEMETRY_1_TO_4 / _5_TO_8;
``RPM`` -> RPM; ``RCOU`` (the PWM outputs, motor commands) -> SERVO_OUTPUT_RAW; ``MSG`` ->
STATUSTEXT; ``PARM`` -> PARAM_VALUE. A log without ``ESC`` or ``RPM`` gets a warning that
rotor speed can come only from the motor commands (or not at all, without ``RCOU``).

Time base: ``TimeUS`` is microseconds since boot. The offset to Unix time comes from the
first ``GPS`` message with a 3D fix and a GPS week (``GWk`` weeks + ``GMS`` ms since the
GPS epoch 1980-01-06, minus the GPS-UTC leap seconds: 18 s since 2017-01-01) minus its
``TimeUS``, confirmed by the next fix; without one the log's times are used as they are
(Unix 0 + time since boot), with a warning.

The log is read twice, one record at a time (memory-mapped): first up to that GPS
message for the time base, then through for the conversion.
"""

from __future__ import annotations

from pathlib import Path

from uav_energy.errors import InputError
from uav_energy.importers.dataflash_converter import (
    NO_ROTOR_SPEED,
    ROTOR_SPEED_FROM_COMMANDS,
    STRUCTURE_MESSAGES,
    Converter,
)
from uav_energy.importers.dataflash_time import gps_to_unix_us, time_base
from uav_energy.importers.report import Progress, ReportBuilder, name_list
from uav_energy.mavlink.dataflash_reader import DataFlashLog
from uav_energy.mavlink.recorder import FrameRecorder

MONITOR_MESSAGES = (
    *("BAT", "BAT2", "CURR", "ESC", *(f"ESC{n}" for n in range(1, 9)), "RPM", "RCOU"),
    *("POS", "GPS", "GPS2", "IMU"),
)
"""The messages whose conversions the monitor uses (battery, rotor speed, motor commands,
position, the accelerometer's thrust): a log with none of them is refused."""

__all__ = ["NO_ROTOR_SPEED", "ROTOR_SPEED_FROM_COMMANDS", "convert", "gps_to_unix_us"]


def convert(src: Path, recorder: FrameRecorder, report: ReportBuilder, progress: Progress) -> None:
    """Convert the DataFlash log ``src`` (see the module)."""
    log = DataFlashLog(src)
    progress.span(0.0, 0.1)
    offset_us = time_base(log, report, progress)
    progress.span(0.1, 1.0)
    Converter(log, offset_us, recorder, report, progress).run()
    if recorder.written and not set(MONITOR_MESSAGES) & set(report.read):
        held = [k for k in report.read if k not in STRUCTURE_MESSAGES]
        raise InputError(
            f"{src}: dataflash: none of the messages the importer converts for the monitor "
            f"(BAT, CURR, ESC, RPM, RCOU, POS, GPS, IMU) is in this log; it holds "
            f"{name_list(held, 'message type')}",
            hint="the importer reads ArduPilot's own messages; a field map (--field-map) "
            'reads only ULog topics so far (docs/importers.md, "Field maps")',
        )
    if not recorder.written:
        first = report.problems[0] if report.problems else None
        where = first.offset if first and first.offset is not None else 0
        records = sum(report.read.values())
        if records == 0:
            why = "no DataFlash record found (no A3 95 header of a defined message type)"
        else:
            kinds = ", ".join(sorted(report.read))
            why = f"the {records} records read ({kinds}) hold nothing the importer converts"
            if first is not None:
                why += f"; reading stopped: {first.reason}"
        raise InputError(
            f"{src}: dataflash: byte {where}: {why}",
            hint="check that this is an ArduPilot DataFlash log (.bin)",
        )
