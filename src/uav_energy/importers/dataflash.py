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

import math
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from uav_energy.errors import InputError
from uav_energy.importers import identity, low_voltage
from uav_energy.importers.decimate import WindowMean
from uav_energy.importers.report import Progress, ReportBuilder, name_list
from uav_energy.mavlink import encode
from uav_energy.mavlink.dataflash_reader import DataFlashDamage, DataFlashLog, DataFlashRecord
from uav_energy.mavlink.dialect import mav_enum
from uav_energy.mavlink.mission_protocol import item_to_message
from uav_energy.mavlink.recorder import FrameRecorder
from uav_energy.mavlink.units import UINT16_MAX, clamp_int, deg_e7
from uav_energy.missions.items import (
    MAV_FRAME_GLOBAL_INT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    MissionItem,
)

GPS_EPOCH_UNIX_S = 315_964_800  # 1980-01-06T00:00:00Z
SECONDS_PER_WEEK = 604_800
# UTC dates from which GPS time was one more second ahead of UTC (IERS Bulletin C); 18 s
# since 2017-01-01.
LEAP_SECOND_DATES_UNIX_S = (
    362_793_600,
    394_329_600,
    425_865_600,
    489_024_000,
    567_993_600,
    631_152_000,
    662_688_000,
    709_948_800,
    741_484_800,
    773_020_800,
    820_454_400,
    867_715_200,
    915_148_800,
    1_136_073_600,
    1_230_768_000,
    1_341_100_800,
    1_435_708_800,
    1_483_228_800,
)
HEARTBEAT_PERIOD_US = 1_000_000
_TICK_GAP_US = 10_000_000  # a heartbeat clock more than this behind or ahead re-anchors
_JUMP_US = 10_000_000  # a TimeUS this far from the previous record's is suspect
_MAX_LOG_TIME_NS = 2**64 - 1
_CONFIRM_US = 1_000_000
_EV_ARMED, _EV_DISARMED = 10, 11  # ArduPilot LogEvent ARMED / DISARMED
_ERR_FAILSAFE_BATT = 6  # ArduPilot LogErrorSubsystem::FAILSAFE_BATT (ERR Subsys)
# ArduPilot FRAME_CLASS -> MAV_TYPE
_FRAME_CLASS_TYPE = {
    1: "QUADROTOR",
    2: "HEXAROTOR",
    3: "OCTOROTOR",
    4: "OCTOROTOR",
    5: "HEXAROTOR",
    7: "TRICOPTER",
}
# DataFlash CMD Frame (MAV_FRAME) -> its _INT variant for MISSION_ITEM_INT
_INT_FRAME = {0: 5, 3: 6, 10: 11, 5: 5, 6: 6, 11: 11}
_STRUCTURE = ("FMT", "FMTU", "UNIT", "MULT")
MONITOR_MESSAGES = (
    *("BAT", "BAT2", "CURR", "ESC", *(f"ESC{n}" for n in range(1, 9)), "RPM", "RCOU"),
    *("POS", "GPS", "GPS2", "IMU"),
)
"""The messages whose conversions the monitor uses (battery, rotor speed, motor commands,
position, the accelerometer's thrust): a log with none of them is refused."""
_INTEGER_FORMATS = frozenset("bBhHiIqQ")  # DataFlash format characters DFReader leaves unscaled
_SERVO_PREFIXES = ("C", "Ch", "Chan")  # RCOU output columns: 3.5+ C1, 3.3-3.4 Ch1, older Chan1
_USED = {
    "PARM": "parameters: sent as PARAM_VALUE; BATT_CAPACITY also gives remaining %, "
    "FRAME_CLASS the vehicle type",
    "EV": "events: ARMED/DISARMED set HEARTBEAT's armed flag",
    "ARM": "arming state: sets HEARTBEAT's armed flag",
    "NKF1": "EKF velocity: used for GLOBAL_POSITION_INT vx, vy, vz",
    "XKF1": "EKF velocity: used for GLOBAL_POSITION_INT vx, vy, vz",
    "ATT": "attitude: its yaw is GLOBAL_POSITION_INT hdg",
    "GPA": "GPS accuracy: used for GPS_RAW_INT epv, h_acc, v_acc, vel_acc",
    "VER": "firmware version: its FWS names the firmware in the log's metadata",
}
# looked at, not converted: what they hold is not rotor speed
_NOT_ROTOR_SPEED = {
    "EDT2": "extended DShot telemetry v2 (stress, status bits): no rotor speed",
    "ESCX": "ESC extended telemetry (duty cycles, flags, power %): no rotor speed",
    "RCO2": "PWM outputs 15-18, a record of their own: not converted (RCOU's 1-14 are)",
}
NO_ROTOR_SPEED = "no ESC/RPM data and no RCOU motor commands: rotor speed unavailable"
ROTOR_SPEED_FROM_COMMANDS = (
    "no ESC/RPM data: rotor speed only from the motor commands (RCOU, sent as SERVO_OUTPUT_RAW)"
)


def gps_to_unix_us(week: int, ms: int) -> int:
    """Unix time (us) of a GPS week + milliseconds of week, less the leap seconds then."""
    gps_s = GPS_EPOCH_UNIX_S + week * SECONDS_PER_WEEK + ms / 1000.0
    leap = 0
    for date in LEAP_SECOND_DATES_UNIX_S:
        if gps_s - (leap + 1) >= date:
            leap += 1
    return (GPS_EPOCH_UNIX_S + week * SECONDS_PER_WEEK - leap) * 1_000_000 + ms * 1000


def _gps_fix_time_us(fields: Mapping[str, Any]) -> int | None:
    """Unix us of a GPS message with a 3D fix and a plausible week, else None."""
    week, ms, status = fields.get("GWk"), fields.get("GMS"), fields.get("Status")
    if not all(isinstance(v, int) for v in (week, ms, status)):
        return None
    assert isinstance(week, int) and isinstance(ms, int) and isinstance(status, int)
    if status < 3 or not 1000 <= week < 4000 or not 0 <= ms < SECONDS_PER_WEEK * 1000:
        return None
    return gps_to_unix_us(week, ms)


def convert(src: Path, recorder: FrameRecorder, report: ReportBuilder, progress: Progress) -> None:
    """Convert the DataFlash log ``src`` (see the module)."""
    log = DataFlashLog(src)
    progress.span(0.0, 0.1)
    offset_us = _time_base(log, report, progress)
    progress.span(0.1, 1.0)
    _Converter(log, offset_us, recorder, report, progress).run()
    if recorder.written and not set(MONITOR_MESSAGES) & set(report.read):
        held = [k for k in report.read if k not in _STRUCTURE]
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


def _time_base(log: DataFlashLog, report: ReportBuilder, progress: Progress) -> int:
    """The Unix offset of the first GPS fix that the next fix confirms (within 1 s: one
    damaged GPS record cannot set the time base), or of the only fix; else 0."""
    first: tuple[int, DataFlashRecord] | None = None
    chosen: tuple[int, DataFlashRecord] | None = None
    for n, rec in enumerate(log.records(decode=("GPS", "GPS2"))):
        if n % 256 == 0:
            progress(log.position / max(1, log.size))
        if not isinstance(rec, DataFlashRecord) or rec.name not in ("GPS", "GPS2"):
            continue
        unix_us, time_us = _gps_fix_time_us(rec.fields), rec.fields.get("TimeUS")
        if unix_us is None or not isinstance(time_us, int):
            continue
        fix = (unix_us - time_us, rec)
        if first is not None and abs(fix[0] - first[0]) < _CONFIRM_US:
            chosen = first
            break
        first = fix
    chosen = chosen or first
    if chosen is not None:
        offset, rec = chosen
        boot = datetime.fromtimestamp(offset / 1e6, UTC).isoformat(timespec="seconds")
        report.time_base = (
            f"GPS: first {rec.name} with a 3D fix (GWk {rec.fields['GWk']}, GMS "
            f"{rec.fields['GMS']}, at TimeUS {rec.fields['TimeUS']}), GPS-UTC leap seconds "
            f"subtracted; offset {offset} us (boot at {boot})"
        )
        return offset
    report.time_base = "fallback: Unix 0 + time since boot (no GPS message with a 3D fix)"
    report.warn(
        "no GPS message with a 3D fix and a GPS week: log times are the time since boot "
        "counted from 1970-01-01T00:00:00Z, not the real date"
    )
    return 0


@dataclass
class _EscGroup:
    """ESC telemetry of up to four motors waiting to go out as one message."""

    first: int
    values: dict[int, Mapping[str, Any]] = field(default_factory=dict)
    t_us: int = 0


class _Converter:
    def __init__(
        self,
        log: DataFlashLog,
        offset_us: int,
        recorder: FrameRecorder,
        report: ReportBuilder,
        progress: Progress,
    ) -> None:
        self.log = log
        self.offset_us = offset_us
        self.rec = recorder
        self.report = report
        self.progress = progress
        self.params: dict[str, float] = {}
        self.armed = False
        self.mode: int | None = None
        self.next_tick_us: int | None = None
        self.velocity_ned: tuple[float, float, float] | None = None
        self.gps_velocity_ned: tuple[float, float, float] | None = None
        self.yaw_deg = math.nan
        self.home_alt_m = math.nan
        self.home_from_orgn = False
        self.cmd_home: tuple[int, DataFlashRecord] | None = None
        self.mission: dict[int, tuple[Any, ...]] = {}
        self.mission_total: int | None = None
        self.seen_pos = False
        self.gpa: Mapping[str, Any] = {}
        self.esc_groups: dict[int, _EscGroup] = {}
        self.esc_counts: Counter[int] = Counter()
        self.rpm_latest: dict[int, float] = {}
        self.formats: dict[str, dict[str, str]] = {}  # message -> column -> format character
        self.first_us: int | None = None
        self.last_us: int | None = None
        self.last_good_us: int | None = None
        self.held: tuple[DataFlashRecord, int] | None = None
        self.last_seen_us = 0
        self.battery_failsafe = False
        self.low_voltage: low_voltage.LowVoltage | None = None
        """BATT_LOW_VOLT replayed on BAT's voltage (made at the first BAT record)."""
        self.low_voltage_note: str | None = None
        self.imu = WindowMean()
        self.handlers = {
            "BAT": self._battery,
            "BAT2": self._battery,
            "CURR": self._battery,
            "POS": self._position,
            "GPS": self._gps,
            "GPS2": self._gps,
            "CMD": self._cmd,
            "ORGN": self._origin,
            "MODE": self._mode,
            "EV": self._event,
            "ARM": self._arm,
            "PARM": self._param,
            "NKF1": self._ekf_velocity,
            "XKF1": self._ekf_velocity,
            "ATT": self._attitude,
            "GPA": self._gps_accuracy,
            "RPM": self._rpm,
            "MSG": self._text,
            "ESC": self._esc,
            "RCOU": self._servo_outputs,
            "ERR": self._error,
            "IMU": self._imu,
            "VER": lambda rec, _t: identity.from_dataflash_version(rec.fields, self.report),
        }
        self.handlers.update({f"ESC{n}": self._esc for n in range(1, 9)})

    def unix_ns(self, t_us: int) -> int | None:
        t = (t_us + self.offset_us) * 1000
        return t if 0 <= t <= _MAX_LOG_TIME_NS else None

    def time_check(self, t_us: int) -> str:
        """``"ok"``; ``"suspect"`` for a TimeUS more than ``_JUMP_US`` from the last good
        one (damaged, or a gap in the log); ``"confirm"`` when it agrees with the suspect
        record held just before it (a real gap: two records agree on it)."""
        last = self.last_good_us
        if last is None or abs(t_us - last) <= _JUMP_US:
            self.last_good_us = t_us
            return "ok"
        if self.held is not None and abs(t_us - self.held[1]) <= _JUMP_US:
            self.last_good_us = t_us
            return "confirm"
        return "suspect"

    def drop_held(self) -> None:
        if self.held is not None:
            rec, t_us = self.held
            self.report.skip(rec.name, "TimeUS far from its neighbours' (damaged record)")
            self.report.problem(rec.offset, f"{rec.name} with an implausible TimeUS {t_us}")
            self.held = None

    def emit(self, msg: Any, t_us: int) -> None:
        """Log ``msg`` at ``t_us``; one outside the Unix-ns range is a skip in the report."""
        t_ns = self.unix_ns(t_us)
        if t_ns is None:
            self.report.skip(
                msg.get_type(), "time outside the Unix-ns range with this time base: not written"
            )
            return
        self.rec.emit_message(msg, t_ns)
        self.report.saw_time(t_ns)

    def emit_item(self, msg: Any, t_us: int) -> None:
        """Log a mission item at ``t_us``; one outside the Unix-ns range is dropped unreported."""
        t_ns = self.unix_ns(t_us)
        if t_ns is not None:
            self.rec.emit_message(msg, t_ns)
            self.report.saw_time(t_ns)

    # --- the pass ---
    def run(self) -> None:
        size = max(1, self.log.size)
        for n, rec in enumerate(self.log.records(decode=set(self.handlers) | {"PARM", "FMT"})):
            if n % 256 == 0:
                self.progress(self.log.position / size)
            if isinstance(rec, DataFlashDamage):
                self._damage(rec)
                continue
            self.report.read[rec.name] += 1
            if rec.name == "FMT":
                self._format(rec)
            t_us = rec.fields.get("TimeUS")
            if not isinstance(t_us, int):
                if rec.name not in _STRUCTURE:
                    self.report.skip(rec.name, "no TimeUS field: cannot be placed in time")
                else:
                    self.report.skip(
                        rec.name, "log structure (format, unit and multiplier definitions)"
                    )
                continue
            verdict = self.time_check(t_us)
            if verdict == "suspect":
                self.drop_held()
                self.held = (rec, t_us)
                continue
            if verdict == "confirm" and self.held is not None:
                held, self.held = self.held, None
                self.report.note(
                    f"TimeUS jumps by {(held[1] - self.last_seen_us) / 1e6:.1f} s at byte {held[0].offset}"
                )
                self._record(*held)
            self.drop_held()
            self._record(rec, t_us)
        self.drop_held()
        self._finish()

    def _record(self, rec: DataFlashRecord, t_us: int) -> None:
        self.last_seen_us = t_us
        self.first_us = t_us if self.first_us is None else min(self.first_us, t_us)
        self.last_us = t_us if self.last_us is None else max(self.last_us, t_us)
        self._heartbeats_until(t_us)
        handler = self.handlers.get(rec.name)
        if handler is None:
            reason = _USED.get(rec.name) or _NOT_ROTOR_SPEED.get(
                rec.name, "no MAVLink mapping in the importer"
            )
            if rec.name in _STRUCTURE:
                reason = "log structure (format, unit and multiplier definitions)"
            self.report.skip(rec.name, reason)
            return
        handler(rec, t_us)

    def _damage(self, rec: DataFlashDamage) -> None:
        if rec.kind == "truncated":
            self.report.problem(
                rec.offset, f"truncated last record: {rec.reason}", rec.length_bytes
            )
        elif rec.kind == "garbage":
            self.report.problem(rec.offset, f"skipped {rec.reason}", rec.length_bytes)
        else:
            self.report.problem(rec.offset, rec.reason, rec.length_bytes)

    def _finish(self) -> None:
        for name, reason in _USED.items():
            if name in self.handlers and self.report.read.get(name):
                self.report.skip(name, reason, self.report.read[name])
        for group in list(self.esc_groups.values()):
            self._flush_esc(group)
        if self.cmd_home is not None and not self.home_from_orgn:
            t_us, rec = self.cmd_home
            self._home(rec.fields, t_us)
            self.report.note(
                "HOME_POSITION from mission item 0 (CMD CNum 0): the log has no ORGN home"
            )
        if self.mission:
            total = self.mission_total
            self.report.note(
                f"mission from CMD: {len(self.mission)} items (MISSION_COUNT {total}): seq 0 home, "
                f"1..{max(self.mission)} the mission; commands {[v[0] for _, v in sorted(self.mission.items())]}"
            )
            if total is not None and len(self.mission) != total:
                self.report.warn(
                    f"the log holds {len(self.mission)} of the mission's {total} items (CTot)"
                )
        if not any(
            k in self.report.read for k in ("RPM", "ESC", *(f"ESC{n}" for n in range(1, 9)))
        ):
            commands = "SERVO_OUTPUT_RAW" in self.rec.written
            self.report.warn(ROTOR_SPEED_FROM_COMMANDS if commands else NO_ROTOR_SPEED)
        if self.low_voltage is not None and self.first_us is not None:
            self.report.note(self.low_voltage.describe(self.first_us / 1e6, scope=" while armed"))
        elif self.low_voltage_note:
            self.report.note(self.low_voltage_note)
        if self.first_us is not None and self.last_us is not None:
            self.report.source_span(self.unix_ns(self.first_us), self.unix_ns(self.last_us))

    # --- heartbeat ---
    def _heartbeats_until(self, t_us: int) -> None:
        if self.mode is None or self.next_tick_us is None:
            return
        if not self.next_tick_us - _TICK_GAP_US <= t_us <= self.next_tick_us + _TICK_GAP_US:
            # a gap in the log (ArduPilot pauses logging while disarmed) or a damaged TimeUS
            self.report.note(
                f"no HEARTBEAT from {self.next_tick_us / 1e6:.1f} to {t_us / 1e6:.1f} s since "
                "boot: the log has no records in between (logging paused?)"
            )
            self.next_tick_us = t_us
        while self.next_tick_us <= t_us:
            self._heartbeat(self.next_tick_us)
            self.next_tick_us += HEARTBEAT_PERIOD_US

    def _heartbeat(self, t_us: int) -> None:
        frame_class = int(self.params.get("FRAME_CLASS", 1))
        mav_type = mav_enum(f"MAV_TYPE_{_FRAME_CLASS_TYPE.get(frame_class, 'QUADROTOR')}")
        self.emit(
            encode.vehicle_heartbeat(
                mav_type=mav_type,
                autopilot=mav_enum("MAV_AUTOPILOT_ARDUPILOTMEGA"),
                custom_mode=self.mode or 0,
                armed=self.armed,
            ),
            t_us,
        )

    def _mode(self, rec: DataFlashRecord, t_us: int) -> None:
        f = rec.fields
        mode = f.get("ModeNum", f.get("Mode"))
        if not isinstance(mode, int):
            self.report.skip("MODE", "no numeric mode")
            return
        first = self.mode is None
        self.mode = clamp_int(mode, 0, 2**32 - 1)
        if first:
            self.next_tick_us = t_us
            self._heartbeats_until(t_us)

    def _event(self, rec: DataFlashRecord, t_us: int) -> None:
        event = rec.fields.get("Id")
        if event == _EV_ARMED:
            self.armed = True
        elif event == _EV_DISARMED:
            self.armed = False

    def _imu(self, rec: DataFlashRecord, t_us: int) -> None:
        """IMU (the first accelerometer: instance 0) -> HIGHRES_IMU, 40 ms means (the thrust
        rung reads the specific force; AccX..Z in m/s^2, body frame)."""
        f = rec.fields
        if clamp_int(f.get("I", f.get("Instance", 0)), 0, 255, unknown=0) != 0:
            return
        got = self.imu.add(t_us, [float(f.get(k, math.nan)) for k in ("AccX", "AccY", "AccZ")])
        if got is not None:
            self.emit(encode.highres_imu(time_usec=got[0], accel_m_s2=got[1]), got[0])

    def _error(self, rec: DataFlashRecord, t_us: int) -> None:
        """ERR: ArduPilot's battery failsafe (subsystem 6; code 1 occurred, 0 resolved) is
        the battery's charge state from then on, as ArduPilot streams it (LOW: its first
        failsafe level, the one the monitor's reserve is judged against)."""
        if rec.fields.get("Subsys") != _ERR_FAILSAFE_BATT:
            return
        code = rec.fields.get("ECode")
        if isinstance(code, int):
            self.battery_failsafe = code != 0

    def _voltage_low(self, volts: float, t_us: int) -> bool:
        """The first pack's BATT_LOW_VOLT failsafe replayed on its logged voltage while armed
        (:func:`.low_voltage.ardupilot`; the parameters precede the first BAT record)."""
        if self.low_voltage_note is None:
            self.low_voltage, self.low_voltage_note = low_voltage.ardupilot(self.params)
        rule = self.low_voltage
        if rule is None:
            return False
        if not self.armed:
            rule.disarmed()
            return rule.low
        return rule.update(t_us / 1e6, volts)

    def _arm(self, rec: DataFlashRecord, t_us: int) -> None:
        state = rec.fields.get("ArmState")
        if isinstance(state, int):
            self.armed = bool(state)

    def _format(self, rec: DataFlashRecord) -> None:
        """Remember a message's column formats (FMT ``Name``, ``Format``, ``Columns``)."""
        f = rec.fields
        name, fmt, columns = f.get("Name"), f.get("Format"), f.get("Columns")
        if isinstance(name, str) and isinstance(fmt, str) and isinstance(columns, str):
            self.formats[name] = dict(zip(columns.split(","), fmt, strict=False))

    def _centi(self, rec: DataFlashRecord, column: str) -> float:
        """``column`` in its SI unit where the log writes it as an integer of hundredths
        (ArduCopter <= 3.4 ``CURR``: Volt in cV, Curr in cA, format ``h``); as it is when
        the column is a float (``f``) or scaled by DFReader already (``c``)."""
        value = float(rec.fields.get(column, math.nan))
        if self.formats.get(rec.name, {}).get(column) in _INTEGER_FORMATS:
            return value / 100.0
        return value

    def _param(self, rec: DataFlashRecord, t_us: int) -> None:
        name, value = rec.fields.get("Name"), rec.fields.get("Value")
        if isinstance(name, str) and isinstance(value, int | float):
            self.params[name] = float(value)
            if math.isfinite(value) and 0 < len(name) <= 16:
                # as a ground station's tlog holds them: the monitor reads the capacity
                self.emit(encode.param_value(name, float(value), 65535, 0), t_us)

    # --- battery ---
    def _battery(self, rec: DataFlashRecord, t_us: int) -> None:
        f = rec.fields
        battery = (
            1
            if rec.name == "BAT2"
            else clamp_int(f.get("Instance", f.get("Inst", 0)), 0, 255, unknown=0)
        )
        volts = self._centi(rec, "Volt")
        amps = self._centi(rec, "Curr")
        used_mah = float(f.get("CurrTot", math.nan))
        energy_wh = float(f.get("EnrgTot", math.nan))
        temp_c = float(f.get("Temp", math.nan))
        capacity = self.params.get(
            "BATT_CAPACITY" if battery == 0 else f"BATT{battery + 1}_CAPACITY", 0.0
        )
        remaining = None
        if capacity > 0 and math.isfinite(used_mah):
            remaining = 100.0 * (1.0 - used_mah / capacity)
        self.emit(
            encode.battery_status(
                battery_id=battery,
                pack_voltage_v=volts,
                current_a=amps,
                consumed_mah=used_mah,
                consumed_energy_j=energy_wh * 3600.0,  # EnrgTot is Wh
                remaining_pct=remaining,
                charge_state=mav_enum(
                    "MAV_BATTERY_CHARGE_STATE_LOW"
                    if self.battery_failsafe or (battery == 0 and self._voltage_low(volts, t_us))
                    else "MAV_BATTERY_CHARGE_STATE_UNDEFINED"
                ),
                temperature_c=temp_c,
                as_logged=True,
            ),
            t_us,
        )
        if battery == 0:
            self.emit(
                encode.sys_status(
                    voltage_v=volts,
                    current_a=amps,
                    remaining_pct=remaining,
                    sensors=(0, 0, 0),
                    load=0,
                    as_logged=True,
                ),
                t_us,
            )

    # --- position ---
    def _position(self, rec: DataFlashRecord, t_us: int) -> None:
        f = rec.fields
        self.seen_pos = True
        alt = float(f.get("Alt", math.nan))
        rel = f.get("RelHomeAlt", f.get("RelAlt"))
        rel_m = float(rel) if isinstance(rel, int | float) else alt - self.home_alt_m
        self._global(
            t_us,
            f.get("Lat", math.nan),
            f.get("Lng", math.nan),
            alt,
            rel_m,
            self.velocity_ned or self.gps_velocity_ned,
        )

    def _global(
        self,
        t_us: int,
        lat: float,
        lon: float,
        alt_m: float,
        rel_m: float,
        vel: tuple[float, float, float] | None,
    ) -> None:
        self.emit(
            encode.global_position_int(
                time_boot_ms=t_us // 1000,
                lat_deg=lat,
                lon_deg=lon,
                alt_amsl_m=alt_m,
                rel_alt_m=rel_m,
                vel_ned_m_s=vel or (0.0, 0.0, 0.0),
                heading_deg=self.yaw_deg,
            ),
            t_us,
        )

    def _ekf_velocity(self, rec: DataFlashRecord, t_us: int) -> None:
        f = rec.fields
        if rec.name == "XKF1" and f.get("C", 0) != 0:
            return  # EKF3 logs one XKF1 per core; core 0 only
        self.velocity_ned = (
            float(f.get("VN", 0.0)),
            float(f.get("VE", 0.0)),
            float(f.get("VD", 0.0)),
        )

    def _attitude(self, rec: DataFlashRecord, t_us: int) -> None:
        self.yaw_deg = float(rec.fields.get("Yaw", math.nan))

    def _gps_accuracy(self, rec: DataFlashRecord, t_us: int) -> None:
        self.gpa = rec.fields

    def _gps(self, rec: DataFlashRecord, t_us: int) -> None:
        f, gpa = rec.fields, self.gpa
        speed, course = float(f.get("Spd", math.nan)), float(f.get("GCrs", math.nan))
        vz = float(f.get("VZ", 0.0))
        if math.isfinite(speed) and math.isfinite(course):
            c = math.radians(course)
            self.gps_velocity_ned = (speed * math.cos(c), speed * math.sin(c), vz)
        alt = float(f.get("Alt", math.nan))
        self.emit(
            encode.gps_raw_int(
                time_usec=t_us,
                fix_type=f.get("Status", 0),
                lat_deg=f.get("Lat", math.nan),
                lon_deg=f.get("Lng", math.nan),
                alt_amsl_m=alt,
                hdop=f.get("HDop", math.nan),
                vdop=gpa.get("VDop", math.nan),
                speed_m_s=speed,
                course_deg=course,
                satellites=f.get("NSats", math.nan),
                h_acc_m=gpa.get("HAcc", math.nan),
                v_acc_m=gpa.get("VAcc", math.nan),
                speed_acc_m_s=gpa.get("SAcc", math.nan),
            ),
            t_us,
        )
        unix_us = _gps_fix_time_us(f)
        if unix_us is not None:
            self.emit(encode.system_time(time_unix_us=unix_us, time_boot_ms=t_us // 1000), t_us)
        if not self.seen_pos and rec.name == "GPS":
            self._global(
                t_us,
                f.get("Lat", math.nan),
                f.get("Lng", math.nan),
                alt,
                alt - self.home_alt_m,
                self.gps_velocity_ned,
            )
            self.report.note(
                "GLOBAL_POSITION_INT from GPS until the first POS (or throughout: no POS)"
            )

    # --- home, origin, mission ---
    def _origin(self, rec: DataFlashRecord, t_us: int) -> None:
        f = rec.fields
        kind = f.get("Type")
        if kind == 1:
            self.home_from_orgn = True
            self._home(f, t_us)
        elif kind == 0:
            self.emit(
                encode.gps_global_origin(
                    lat_deg=f.get("Lat", math.nan),
                    lon_deg=f.get("Lng", math.nan),
                    alt_amsl_m=f.get("Alt", math.nan),
                    time_us=t_us,
                ),
                t_us,
            )
        else:
            self.report.skip("ORGN", f"origin type {kind!r} is neither EKF origin (0) nor home (1)")

    def _home(self, f: Mapping[str, Any], t_us: int) -> None:
        alt = float(f.get("Alt", math.nan))
        self.home_alt_m = alt
        self.emit(
            encode.home_position(
                lat_deg=f.get("Lat", math.nan),
                lon_deg=f.get("Lng", math.nan),
                alt_amsl_m=alt,
                time_us=t_us,
            ),
            t_us,
        )

    def _cmd(self, rec: DataFlashRecord, t_us: int) -> None:
        f = rec.fields
        seq = f.get("CNum")
        if not isinstance(seq, int):
            self.report.skip("CMD", "no CNum")
            return
        total = f.get("CTot")
        if isinstance(total, int):
            self.mission_total = total
        content = tuple(
            f.get(k) for k in ("CId", "Prm1", "Prm2", "Prm3", "Prm4", "Lat", "Lng", "Alt", "Frame")
        )
        known = self.mission.get(seq)
        if known == content:
            self.report.skip("CMD", "re-logged when its mission item started (already sent)")
            return
        if known is not None:
            self.report.note(f"mission item {seq} changed during the log: sent again")
        self.mission[seq] = content
        if seq == 0:
            self.cmd_home = (t_us, rec)
            if math.isnan(self.home_alt_m):
                self.home_alt_m = float(f.get("Alt", math.nan))
        log_frame = f.get("Frame")
        if isinstance(log_frame, int) and log_frame in _INT_FRAME:
            frame = _INT_FRAME[log_frame]
        else:
            frame = MAV_FRAME_GLOBAL_INT if seq == 0 else MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
        item = MissionItem(
            seq=seq,
            command=clamp_int(f.get("CId", 0), 0, UINT16_MAX, unknown=0),
            frame=frame,
            param1=float(f.get("Prm1", 0.0)),
            param2=float(f.get("Prm2", 0.0)),
            param3=float(f.get("Prm3", 0.0)),
            param4=float(f.get("Prm4", 0.0)),
            x=deg_e7(f.get("Lat", 0.0)),
            y=deg_e7(f.get("Lng", 0.0)),
            z=float(f.get("Alt", 0.0)),
        )
        self.emit_item(item_to_message(item, 0, 0), t_us)

    # --- rotors, text ---
    def _esc(self, rec: DataFlashRecord, t_us: int) -> None:
        f = rec.fields
        if rec.name == "ESC":
            instance = clamp_int(f.get("Instance", f.get("Inst", 0)), 0, 255, unknown=0)
        else:
            instance = int(rec.name[3:]) - 1
        if instance > 7:
            self.report.skip(rec.name, f"ESC instance {instance} > 7: no MAVLink message holds it")
            return
        first = instance // 4 * 4
        group = self.esc_groups.setdefault(first, _EscGroup(first))
        if instance in group.values:
            self._flush_esc(group)
        self.esc_counts[instance] += 1
        group.values[instance] = f
        group.t_us = t_us

    def _flush_esc(self, group: _EscGroup) -> None:
        if not group.values:
            return
        slots = [group.values.get(group.first + k) for k in range(4)]

        def col(key: str) -> list[float]:  # an ESC that did not report: 0
            return [0.0 if s is None else float(s.get(key, math.nan)) for s in slots]

        self.emit(
            encode.esc_telemetry(
                group.first,
                temperatures_c=col("Temp"),
                voltages_v=col("Volt"),
                currents_a=col("Curr"),
                total_mah=col("CTot"),
                rpm=col("RPM"),
                counts=[self.esc_counts[group.first + k] for k in range(4)],
            ),
            group.t_us,
        )
        group.values = {}

    def _servo_outputs(self, rec: DataFlashRecord, t_us: int) -> None:
        """RCOU: outputs 1-14 (us) as SERVO_OUTPUT_RAW port 0, as ArduPilot streams them."""
        f = rec.fields
        outputs = [_servo_column(f, n) for n in range(1, encode.SERVO_OUTPUTS + 1)]
        self.emit(encode.servo_output_raw(time_usec=t_us, port=0, outputs_us=outputs), t_us)

    def _rpm(self, rec: DataFlashRecord, t_us: int) -> None:
        f = rec.fields
        if "rpm1" in f:
            rpm1, rpm2 = float(f.get("rpm1", -1.0)), float(f.get("rpm2", -1.0))
        else:
            instance = clamp_int(f.get("I", f.get("Instance", 0)), 0, 255, unknown=0)
            self.rpm_latest[instance] = float(f.get("RPM", -1.0))
            rpm1, rpm2 = self.rpm_latest.get(0, -1.0), self.rpm_latest.get(1, -1.0)
        self.emit(encode.rpm(rpm1, rpm2), t_us)

    def _text(self, rec: DataFlashRecord, t_us: int) -> None:
        text = str(rec.fields.get("Message", ""))
        identity.from_dataflash_text(text, self.report)  # the boot banner: firmware, board
        raw = text.encode("utf-8", "replace")
        if len(raw) > encode.STATUSTEXT_BYTES:
            self.report.skip("MSG", "longer than STATUSTEXT's 50 bytes: cut")
        cut = raw[: encode.STATUSTEXT_BYTES].decode("utf-8", "ignore")  # whole characters
        self.emit(encode.statustext(cut, mav_enum("MAV_SEVERITY_INFO")), t_us)


def _servo_column(f: Mapping[str, Any], n: int) -> float:
    """RCOU output ``n`` (us) under any of its names; NaN when the record has none."""
    for prefix in _SERVO_PREFIXES:
        value = f.get(f"{prefix}{n}")
        if isinstance(value, int | float):
            return float(value)
    return math.nan
