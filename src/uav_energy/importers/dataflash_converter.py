"""The DataFlash records to MAVLink messages, one handler per record on one time base: the
pass over the log, time checks and damage, the heartbeat clock, the battery, the rotors, the
motor commands, the parameters and text. The position, home and mission handlers are
:class:`~.dataflash_navigation.Navigation`'s. One class because the handlers share the time
base and the vehicle's state; it stays whole past ~400 lines for that reason."""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from uav_energy.importers import identity, low_voltage
from uav_energy.importers.dataflash_navigation import Navigation
from uav_energy.importers.decimate import WindowMean
from uav_energy.importers.report import Progress, ReportBuilder
from uav_energy.mavlink import encode
from uav_energy.mavlink.dataflash_reader import DataFlashDamage, DataFlashLog, DataFlashRecord
from uav_energy.mavlink.dialect import mav_enum
from uav_energy.mavlink.recorder import FrameRecorder
from uav_energy.mavlink.units import clamp_int

HEARTBEAT_PERIOD_US = 1_000_000
_TICK_GAP_US = 10_000_000  # a heartbeat clock more than this behind or ahead re-anchors
_JUMP_US = 10_000_000  # a TimeUS this far from the previous record's is suspect
_MAX_LOG_TIME_NS = 2**64 - 1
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
STRUCTURE_MESSAGES = ("FMT", "FMTU", "UNIT", "MULT")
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


@dataclass
class _EscGroup:
    """ESC telemetry of up to four motors waiting to go out as one message."""

    first: int
    values: dict[int, Mapping[str, Any]] = field(default_factory=dict)
    t_us: int = 0


class Converter(Navigation):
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
                if rec.name not in STRUCTURE_MESSAGES:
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
            if rec.name in STRUCTURE_MESSAGES:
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
