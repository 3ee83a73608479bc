"""The DataFlash records of where the vehicle is and where it goes: ``POS``, ``GPS``/``GPS2``
(with ``GPA``'s accuracy, the EKF's velocity ``NKF1``/``XKF1`` and ``ATT``'s yaw) ->
GLOBAL_POSITION_INT, GPS_RAW_INT and SYSTEM_TIME; ``ORGN`` -> HOME_POSITION and
GPS_GLOBAL_ORIGIN; ``CMD`` -> MISSION_ITEM_INT. A mixin of the converter
(:mod:`.dataflash_converter`), whose state it reads and sets."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from uav_energy.importers.dataflash_time import gps_fix_time_us
from uav_energy.importers.report import ReportBuilder
from uav_energy.mavlink import encode
from uav_energy.mavlink.dataflash_reader import DataFlashRecord
from uav_energy.mavlink.mission_protocol import item_to_message
from uav_energy.mavlink.units import UINT16_MAX, clamp_int, deg_e7
from uav_energy.missions.items import (
    MAV_FRAME_GLOBAL_INT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    MissionItem,
)

# DataFlash CMD Frame (MAV_FRAME) -> its _INT variant for MISSION_ITEM_INT
_INT_FRAME = {0: 5, 3: 6, 10: 11, 5: 5, 6: 6, 11: 11}


class Navigation:
    """The position, home and mission handlers (a mixin of the DataFlash converter)."""

    if TYPE_CHECKING:
        report: ReportBuilder
        params: dict[str, float]
        velocity_ned: tuple[float, float, float] | None
        gps_velocity_ned: tuple[float, float, float] | None
        yaw_deg: float
        home_alt_m: float
        home_from_orgn: bool
        cmd_home: tuple[int, DataFlashRecord] | None
        mission: dict[int, tuple[Any, ...]]
        mission_total: int | None
        seen_pos: bool
        gpa: Mapping[str, Any]

        def emit(self, msg: Any, t_us: int) -> None: ...
        def emit_item(self, msg: Any, t_us: int) -> None: ...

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
        unix_us = gps_fix_time_us(f)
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
