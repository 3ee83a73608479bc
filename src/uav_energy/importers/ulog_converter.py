"""The ULog topics to MAVLink messages, one handler per topic on one time base (the
topics' rows merged in time order): the table of handlers is one class because they share
the time base, the home and the sensors' state; it stays whole past ~400 lines for that
reason (each handler is a few lines, read top to bottom)."""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from uav_energy.importers.decimate import WindowMean
from uav_energy.importers.report import Progress, ReportBuilder
from uav_energy.importers.ulog_file import Topic, rows
from uav_energy.importers.ulog_mission import SAME_SETPOINT_M, reconstruct_mission
from uav_energy.mavlink import encode
from uav_energy.mavlink.dialect import mav_enum
from uav_energy.mavlink.mission_protocol import item_to_message
from uav_energy.mavlink.recorder import FrameRecorder
from uav_energy.mavlink.units import INT32_MAX, INT32_MIN, UINT32_MAX, clamp_int, deg_e7
from uav_energy.missions.items import (
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL_INT,
    MissionItem,
)

_PWM_CEILING_US = 2500  # no PWM pulse is longer; larger outputs are another unit
NAN = math.nan
_MAX_ESCS = 8
_PLAUSIBLE_UTC_US = 946_684_800_000_000  # 2000-01-01
_CONFIRM_US = 1_000_000
_MAX_LOG_TIME_NS = 2**64 - 1
# PX4 vehicle_status.nav_state -> (custom main mode, auto sub mode), px4_custom_mode.h
_MAIN_MANUAL, _MAIN_ALTCTL, _MAIN_POSCTL, _MAIN_AUTO, _MAIN_ACRO = 1, 2, 3, 4, 5
_MAIN_OFFBOARD, _MAIN_STABILIZED, _MAIN_RATTITUDE = 6, 7, 8
_AUTO_TAKEOFF, _AUTO_LOITER, _AUTO_MISSION, _AUTO_RTL, _AUTO_LAND = 2, 3, 4, 5, 6
_AUTO_FOLLOW, _AUTO_PRECLAND = 8, 9
_NAV_STATE_MODE = {
    0: (_MAIN_MANUAL, 0),
    1: (_MAIN_ALTCTL, 0),
    2: (_MAIN_POSCTL, 0),
    3: (_MAIN_AUTO, _AUTO_MISSION),
    4: (_MAIN_AUTO, _AUTO_LOITER),
    5: (_MAIN_AUTO, _AUTO_RTL),
    8: (_MAIN_AUTO, _AUTO_LAND),
    9: (_MAIN_AUTO, _AUTO_LAND),
    10: (_MAIN_ACRO, 0),
    12: (_MAIN_AUTO, _AUTO_LAND),
    14: (_MAIN_OFFBOARD, 0),
    15: (_MAIN_STABILIZED, 0),
    16: (_MAIN_RATTITUDE, 0),
    17: (_MAIN_AUTO, _AUTO_TAKEOFF),
    18: (_MAIN_AUTO, _AUTO_LAND),
    19: (_MAIN_AUTO, _AUTO_FOLLOW),
    20: (_MAIN_AUTO, _AUTO_PRECLAND),
}
_ARMING_STATE_ARMED = 2


class Converter:
    def __init__(
        self,
        src: Path,
        topics: dict[str, Topic],
        recorder: FrameRecorder,
        report: ReportBuilder,
        progress: Progress,
    ) -> None:
        self.src = src
        self.topics = topics
        self.rec = recorder
        self.report = report
        self.progress = progress
        self.offset_us = self._time_base()
        self.sensors: tuple[int, int, int] = (0, 0, 0)
        self.home_alt_m = self._initial_home_alt()
        self.handlers: dict[str, Callable[[Topic, int, int, int], None]] = {
            "esc_status": self._esc_status,
            "battery_status": self._battery_status,
            "vehicle_local_position": self._local_position,
            "vehicle_global_position": self._global_position,
            "vehicle_gps_position": self._gps_position,
            "home_position": self._home_position,
            "wind_estimate": self._wind,
            "vehicle_status": self._status,
            "sensor_combined": self._imu,
            "__text__": self._text,
            "__params__": self._param,
        }
        for name in topics:
            if name.partition("[")[0] == "actuator_outputs":
                self.handlers[name] = self._actuator_outputs
        self.early = 0
        self.imu = WindowMean()
        self.global_from_gps = True  # False: a field map's [position] gives GLOBAL_POSITION_INT

    # --- time ---
    def _time_base(self) -> int:
        """``time_utc_usec - timestamp`` of the first GPS sample with a UTC time that the
        next such sample confirms (within 1 s: one damaged sample cannot set the time base;
        the samples differ by the GPS driver's publication jitter, ~20 ms in the real log)."""
        gps = self.topics.get("vehicle_gps_position")
        offsets: list[tuple[int, int]] = []
        if gps is not None and gps.has("time_utc_usec"):
            for t_us, utc in zip(gps.t_us, gps.col("time_utc_usec"), strict=True):
                if isinstance(utc, int) and utc > _PLAUSIBLE_UTC_US:
                    offsets.append((utc - t_us, t_us))
        chosen = next(
            (a for a, b in itertools.pairwise(offsets) if abs(a[0] - b[0]) < _CONFIRM_US),
            offsets[0] if offsets else None,
        )
        if chosen is not None:
            offset, t_us = chosen
            boot = datetime.fromtimestamp(offset / 1e6, UTC).isoformat(timespec="seconds")
            self.report.time_base = (
                "GPS UTC: vehicle_gps_position.time_utc_usec - timestamp of the sample at boot "
                f"time {t_us / 1e6:.3f} s; offset {offset} us (boot at {boot})"
            )
            return offset
        self.report.time_base = "fallback: Unix 0 + time since boot (no GPS UTC time in the log)"
        self.report.warn(
            "no GPS UTC time in the log (vehicle_gps_position.time_utc_usec): log times are "
            "the time since boot counted from 1970-01-01T00:00:00Z, not the real date"
        )
        return 0

    def unix_ns(self, t_us: int) -> int | None:
        t = (t_us + self.offset_us) * 1000
        if not 0 <= t <= _MAX_LOG_TIME_NS:
            self.early += 1
            return None
        return t

    def _initial_home_alt(self) -> float:
        home = self.topics.get("home_position")
        if home is not None and len(home):
            return float(home.col("alt")[0])
        lpos = self.topics.get("vehicle_local_position")
        if lpos is not None and lpos.has("ref_alt") and len(lpos):
            return float(lpos.col("ref_alt")[0])
        return NAN

    # --- the merged stream ---
    def run(self) -> None:
        total = sum(len(t) for t in self.topics.values()) or 1
        streams = [
            rows(k, topic)
            for k, (name, topic) in enumerate(self.topics.items())
            if name in self.handlers
        ]
        names = list(self.topics)
        mission_done = "position_setpoint_triplet" not in self.topics
        for n, (t_us, k, i) in enumerate(heapq.merge(*streams)):
            t_ns = self.unix_ns(t_us)
            if t_ns is None:
                continue
            if not mission_done:
                self._mission(t_us, t_ns)
                mission_done = True
            self.handlers[names[k]](self.topics[names[k]], i, t_us, t_ns)
            self.report.saw_time(t_ns)
            if n % 64 == 0:
                self.progress(n / total)
        if self.early:
            self.report.skip(
                "(all topics)", "time outside the Unix-ns range with this time base", self.early
            )
        for topic in self.topics.values():
            if topic.damaged:
                self.report.skip(
                    topic.name,
                    "timestamp a spike away from its neighbours' (damaged)",
                    len(topic.damaged),
                )
        self._note_output_units()
        if "position_setpoint_triplet" in self.topics:
            sp = self.topics["position_setpoint_triplet"]
            self.report.skip(
                "position_setpoint_triplet", "used to reconstruct the mission", len(sp)
            )

    def emit(self, msg: Any, t_ns: int) -> None:
        self.rec.emit_message(msg, t_ns)

    # --- topics ---
    def _param(self, tp: Topic, i: int, t_us: int, t_ns: int) -> None:
        self.emit(encode.param_value(tp.col("name")[i], tp.col("value")[i], i, len(tp)), t_ns)

    def _imu(self, tp: Topic, i: int, t_us: int, t_ns: int) -> None:
        """sensor_combined's accelerometer -> HIGHRES_IMU, 40 ms means (the thrust rung)."""
        cols = [f"accelerometer_m_s2[{k}]" for k in range(3)]
        if not all(tp.has(c) for c in cols):
            return
        got = self.imu.add(t_us, [tp.col(c)[i] for c in cols])
        if got is not None:
            t_out = self.unix_ns(got[0])
            if t_out is not None:
                self.emit(encode.highres_imu(time_usec=got[0], accel_m_s2=got[1]), t_out)

    def _actuator_outputs(self, tp: Topic, i: int, t_us: int, t_ns: int) -> None:
        """The outputs ``output[0..noutputs-1]`` as PX4 streams them (SERVO_OUTPUT_RAW_N
        of instance N): PWM in us, or the output driver's own unit (see
        :meth:`_note_output_units`); outputs beyond ``noutputs`` 0 (unused)."""
        count = clamp_int(tp.col("noutputs")[i], 0, 16, unknown=16) if tp.has("noutputs") else 16
        outputs = [
            tp.col(f"output[{k}]")[i] if k < count and tp.has(f"output[{k}]") else NAN
            for k in range(encode.SERVO_OUTPUTS)
        ]
        self.emit(
            encode.servo_output_raw(time_usec=t_us, port=tp.instance, outputs_us=outputs), t_ns
        )

    def _note_output_units(self) -> None:
        """A note per actuator_outputs instance whose outputs are no PWM pulse widths:
        PX4 v1.9's UAVCAN ESC driver publishes its raw commands, 0..8191."""
        params = self.topics.get("__params__")
        uavcan = NAN
        if params is not None and "UAVCAN_ENABLE" in params.col("name"):
            uavcan = params.col("value")[params.col("name").index("UAVCAN_ENABLE")]
        for name, tp in self.topics.items():
            if name.partition("[")[0] != "actuator_outputs" or not len(tp):
                continue
            outputs = [tp.col(k) for k in (f"output[{j}]" for j in range(16)) if tp.has(k)]
            peak = max((v for col in outputs for v in col if math.isfinite(v)), default=0.0)
            if peak <= _PWM_CEILING_US:
                continue
            what = (
                f"with UAVCAN_ENABLE {uavcan:g} (>= 3: UAVCAN ESCs) these are UAVCAN ESC raw "
                "commands, 0..8191 (esc_status esc_setpoint_raw)"
                if uavcan >= 3
                else "the output driver's own unit, not us"
            )
            self.report.note(
                f"{name} (SERVO_OUTPUT_RAW port {tp.instance}) reaches {peak:.0f}, more than "
                f"any PWM pulse in us: {what}; sent as they are, as PX4 streams them"
            )

    def _esc_status(self, tp: Topic, i: int, t_us: int, t_ns: int) -> None:
        count = clamp_int(tp.col("esc_count")[i], 0, _MAX_ESCS, unknown=0)
        if count == 0:
            self.report.skip("esc_status", "esc_count is 0: no ESC in the message")
            return
        for first in range(0, count, 4):  # one message per four ESCs, index = the first
            escs = [
                k if k < count and tp.has(f"esc[{k}].esc_rpm") else None
                for k in range(first, first + 4)
            ]

            def per_esc(name: str, escs: list[int | None] = escs) -> list[Any]:
                """The ESCs' values of ``name``; 0 for an ESC that is not there."""
                return [0 if k is None else tp.col(f"esc[{k}].{name}")[i] for k in escs]

            self.emit(
                encode.esc_status(
                    index=first,
                    time_usec=t_us,
                    rpm=per_esc("esc_rpm"),
                    voltages_v=per_esc("esc_voltage"),
                    currents_a=per_esc("esc_current"),
                ),
                t_ns,
            )
            self.emit(
                encode.esc_info(
                    index=first,
                    time_usec=t_us,
                    counter=tp.col("counter")[i],
                    count=count,
                    connection_type=tp.col("esc_connectiontype")[i],
                    present=sum(1 << j for j, k in enumerate(escs) if k is not None),
                    error_counts=per_esc("esc_errorcount"),
                    temperatures_c=[_esc_celsius(t) for t in per_esc("esc_temperature")],
                ),
                t_ns,
            )

    def _battery_status(self, tp: Topic, i: int, t_us: int, t_ns: int) -> None:
        volts = float(tp.col("voltage_v")[i])
        amps = float(tp.col("current_a")[i])
        remaining = float(tp.col("remaining")[i])
        # PX4 v1.9 reports an unknown current or remaining as -1 (any negative: unknown)
        current_a = NAN if amps < 0 else amps
        pct = NAN if remaining < 0 else remaining * 100.0
        warning = clamp_int(tp.col("warning")[i], 0, 255, unknown=255) if tp.has("warning") else 255
        temp_c = float(tp.col("temperature")[i]) if tp.has("temperature") else NAN
        minutes = float(tp.col("run_time_to_empty")[i]) if tp.has("run_time_to_empty") else 0.0
        self.emit(
            encode.battery_status(
                battery_id=0,
                pack_voltage_v=volts,
                current_a=current_a,
                consumed_mah=tp.col("discharged_mah")[i],
                consumed_energy_j=None,
                remaining_pct=pct,
                time_remaining_s=minutes * 60.0,
                charge_state=warning + 1 if warning <= 4 else 0,
                temperature_c=temp_c,
                as_logged=True,
            ),
            t_ns,
        )
        self.emit(
            encode.sys_status(
                voltage_v=volts,
                current_a=current_a,
                remaining_pct=pct,
                sensors=self.sensors,
                load=0,
                as_logged=True,
            ),
            t_ns,
        )

    def _local_position(self, tp: Topic, i: int, t_us: int, t_ns: int) -> None:
        self.emit(
            encode.local_position_ned(
                time_boot_ms=t_us // 1000,
                pos_ned_m=(tp.col("x")[i], tp.col("y")[i], tp.col("z")[i]),
                vel_ned_m_s=(tp.col("vx")[i], tp.col("vy")[i], tp.col("vz")[i]),
            ),
            t_ns,
        )
        if "home_position" not in self.topics and tp.has("ref_alt"):
            self.home_alt_m = float(tp.col("ref_alt")[i])

    def _global_position(self, tp: Topic, i: int, t_us: int, t_ns: int) -> None:
        alt = float(tp.col("alt")[i])
        self._emit_global(
            t_us,
            t_ns,
            tp.col("lat")[i],
            tp.col("lon")[i],
            alt,
            (tp.col("vel_n")[i], tp.col("vel_e")[i], tp.col("vel_d")[i]),
            float(tp.col("yaw")[i]),
        )

    def _emit_global(
        self,
        t_us: int,
        t_ns: int,
        lat_deg: float,
        lon_deg: float,
        alt_m: float,
        vel_ned: tuple[float, float, float],
        yaw_rad: float,
    ) -> None:
        self.emit(
            encode.global_position_int(
                time_boot_ms=t_us // 1000,
                lat_deg=lat_deg,
                lon_deg=lon_deg,
                alt_amsl_m=alt_m,
                rel_alt_m=alt_m - self.home_alt_m,
                vel_ned_m_s=vel_ned,
                heading_deg=math.degrees(yaw_rad),
            ),
            t_ns,
        )

    def _gps_position(self, tp: Topic, i: int, t_us: int, t_ns: int) -> None:
        lat, lon = _int_si(tp.col("lat")[i], 1e7), _int_si(tp.col("lon")[i], 1e7)
        alt_m = _int_si(tp.col("alt")[i], 1000.0)
        self.emit(
            encode.gps_raw_int(
                time_usec=t_us,
                fix_type=tp.col("fix_type")[i],
                lat_deg=lat,
                lon_deg=lon,
                alt_amsl_m=alt_m,
                hdop=tp.col("hdop")[i],
                vdop=tp.col("vdop")[i],
                speed_m_s=tp.col("vel_m_s")[i],
                course_deg=math.degrees(tp.col("cog_rad")[i]),
                satellites=tp.col("satellites_used")[i],
                alt_ellipsoid_m=_int_si(tp.col("alt_ellipsoid")[i], 1000.0),
                h_acc_m=tp.col("eph")[i],
                v_acc_m=tp.col("epv")[i],
            ),
            t_ns,
        )
        utc = tp.col("time_utc_usec")[i]
        if isinstance(utc, int) and utc > _PLAUSIBLE_UTC_US:
            self.emit(encode.system_time(time_unix_us=utc, time_boot_ms=t_us // 1000), t_ns)
        if "vehicle_global_position" not in self.topics and self.global_from_gps:
            vel = (tp.col("vel_n_m_s")[i], tp.col("vel_e_m_s")[i], tp.col("vel_d_m_s")[i])
            self._emit_global(t_us, t_ns, lat, lon, alt_m, vel, NAN)

    def _home_position(self, tp: Topic, i: int, t_us: int, t_ns: int) -> None:
        alt, yaw = float(tp.col("alt")[i]), float(tp.col("yaw")[i])
        self.home_alt_m = alt
        self.emit(
            encode.home_position(
                lat_deg=tp.col("lat")[i],
                lon_deg=tp.col("lon")[i],
                alt_amsl_m=alt,
                time_us=t_us,
                pos_ned_m=(tp.col("x")[i], tp.col("y")[i], tp.col("z")[i]),
                yaw_rad=yaw,
            ),
            t_ns,
        )

    def _wind(self, tp: Topic, i: int, t_us: int, t_ns: int) -> None:
        var = float(tp.col("variance_north")[i]) + float(tp.col("variance_east")[i])
        wind = (tp.col("windspeed_north")[i], tp.col("windspeed_east")[i], NAN)
        self.emit(encode.wind_cov(time_usec=t_us, wind_ned_m_s=wind, var_horiz=var), t_ns)

    def _status(self, tp: Topic, i: int, t_us: int, t_ns: int) -> None:
        present, enabled, health = (
            clamp_int(tp.col(f"onboard_control_sensors_{k}")[i], 0, UINT32_MAX, unknown=0)
            for k in ("present", "enabled", "health")
        )
        self.sensors = (present, enabled, health)
        nav_state = clamp_int(tp.col("nav_state")[i], 0, 255, unknown=255)
        main, sub = _NAV_STATE_MODE.get(nav_state, (0, 0))
        if main == 0:
            self.report.skip(
                "vehicle_status", f"nav_state {nav_state} has no PX4 custom mode: sent as 0"
            )
        armed = clamp_int(tp.col("arming_state")[i], 0, 255, unknown=0) == _ARMING_STATE_ARMED
        system_type = clamp_int(tp.col("system_type")[i], 0, 255, unknown=0)
        self.emit(
            encode.vehicle_heartbeat(
                mav_type=system_type or mav_enum("MAV_TYPE_QUADROTOR"),
                autopilot=mav_enum("MAV_AUTOPILOT_PX4"),
                custom_mode=(main << 16) | (sub << 24),
                armed=armed,
                auto=main == _MAIN_AUTO,
            ),
            t_ns,
        )

    def _text(self, tp: Topic, i: int, t_us: int, t_ns: int) -> None:
        text = str(tp.col("text")[i])
        if len(text.encode()) > encode.STATUSTEXT_BYTES:
            self.report.skip("logged text", "longer than STATUSTEXT's 50 bytes: cut")
        cut = text.encode()[: encode.STATUSTEXT_BYTES].decode("utf-8", "ignore")  # whole characters
        severity = clamp_int(tp.col("level")[i], 0, 7, unknown=6) & 7
        self.emit(encode.statustext(cut, severity), t_ns)

    # --- mission ---
    def _mission(self, t_us: int, t_ns: int) -> None:
        sp = self.topics["position_setpoint_triplet"]
        home = self._home()
        items = reconstruct_mission(sp)
        if not items:
            self.report.note("position_setpoint_triplet holds no valid setpoint: no mission")
            return
        target = (0, 0)  # broadcast: a log has no ground station to address
        if home is not None:
            lat, lon, alt, _ = home
            self.emit(
                item_to_message(
                    MissionItem(
                        seq=0,
                        command=MAV_CMD_NAV_WAYPOINT,
                        frame=MAV_FRAME_GLOBAL_INT,
                        x=deg_e7(lat),
                        y=deg_e7(lon),
                        z=alt,
                    ),
                    *target,
                ),
                t_ns,
            )
        for item in items:
            self.emit(item_to_message(item, *target), t_ns)
        self.report.note(
            f"mission reconstructed from setpoints: PX4 v1.9 logs no mission topic, so the "
            f"{len(items)} distinct position_setpoint_triplet.current setpoints (of {len(sp)} "
            f"samples; consecutive setpoints within {SAME_SETPOINT_M:g} m horizontally are one, "
            f"the last kept) became MISSION_ITEM_INT seq 1..{len(items)}, frame GLOBAL_INT "
            "(altitude AMSL)"
            + (f"; seq 0 is home from {home[3]}" if home else "; no home known: no seq 0")
        )
        if home is not None and home[3] != "home_position":
            self.report.warn(
                f"the log has no home_position: the home (HOME_POSITION, mission seq 0) is {home[3]}, "
                "the EKF origin, not necessarily where the vehicle armed"
            )
        if home is not None and "home_position" not in self.topics:
            lat, lon, alt, _ = home
            self.emit(
                encode.home_position(lat_deg=lat, lon_deg=lon, alt_amsl_m=alt, time_us=t_us), t_ns
            )

    def _home(self) -> tuple[float, float, float, str] | None:
        home = self.topics.get("home_position")
        if home is not None and len(home):
            return (
                float(home.col("lat")[0]),
                float(home.col("lon")[0]),
                float(home.col("alt")[0]),
                "home_position",
            )
        lpos = self.topics.get("vehicle_local_position")
        if lpos is not None and lpos.has("ref_lat"):
            for k in range(len(lpos)):
                lat, lon = float(lpos.col("ref_lat")[k]), float(lpos.col("ref_lon")[k])
                if math.isfinite(lat) and math.isfinite(lon) and (lat, lon) != (0.0, 0.0):
                    return (
                        lat,
                        lon,
                        float(lpos.col("ref_alt")[k]),
                        "vehicle_local_position.ref_lat/ref_lon/ref_alt",
                    )
        return None


def _esc_celsius(value: float) -> float:
    """An ESC temperature in degC; PX4 v1.9 UAVCAN ESCs report kelvin (values >= 200 are
    taken as K, smaller ones as degC); 0 or NaN is no sensor (NaN)."""
    t = float(value)
    if not t or math.isnan(t):
        return NAN
    return t - 273.15 if t >= 200.0 else t


def _int_si(raw: float, per_unit: float) -> float:
    """A ULog integer column (degE7, mm) in SI units (degrees, m); NaN (a column the log
    lacks) is 0, as MAVLink's unknown position."""
    return clamp_int(raw, INT32_MIN, INT32_MAX, unknown=0) / per_unit
