"""One Betaflight blackbox flight as SI columns (:class:`BlackboxFlight`), from the frames
orangebox decoded (:mod:`uav_energy.importers.betaflight`), and the header values the
import passes on as parameters.

Units of Betaflight 4.x (checked against a real 4.5.1 log): ``time`` us since boot,
``eRPM[k]`` electrical rpm / 100, ``vbatLatest`` 0.01 V, ``amperageLatest`` 0.01 A. Other
firmware (Betaflight 3.x, Cleanflight, INAV) logs battery and GPS fields in other units:
they are not converted, with a warning; the rotor speed is. Mechanical rpm = eRPM /
(``motor_poles`` / 2).
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from datetime import datetime
from typing import Any

import numpy as np

from uav_energy.importers.report import ReportBuilder

DEFAULT_MOTOR_POLES = 14
DEFAULT_IBATA_SCALE = 400
NO_ROTOR_SPEED = (
    "no eRPM: rotor speed unavailable (the log has no eRPM fields: bidirectional DShot "
    "off or the field disabled; the motor commands are sent as SERVO_OUTPUT_RAW)"
)
GPS_FIELDS = (
    "GPS_numSat",
    "GPS_coord[0]",
    "GPS_coord[1]",
    "GPS_altitude",
    "GPS_speed",
    "GPS_ground_course",
)
_PLAUSIBLE_UNIX_US = 946_684_800_000_000  # 2000-01-01


@dataclass(frozen=True)
class BlackboxFlight:
    """One flight's frames in SI units, one row per main frame (in time order).

    ``rotor_rpm`` and ``motor_commands`` are (frames, motors) arrays; None when the log has
    no such fields (or, for the battery and GPS, when their units are not known)."""

    number: int
    time_us: np.ndarray
    rotor_rpm: np.ndarray | None
    motor_commands: np.ndarray | None
    motor_output: tuple[float, float] | None
    voltage_v: np.ndarray | None
    current_a: np.ndarray | None
    flight_mode: np.ndarray
    gps: Mapping[str, np.ndarray] | None
    params: tuple[tuple[str, float], ...]
    firmware: str
    start_unix_us: int | None
    start_text: str


# --- frames -> SI columns ----------------------------------------------------------------


def flight_columns(
    number: int,
    headers: Mapping[str, Any],
    columns: Sequence[str],
    rows: Sequence[Sequence[Any]],
    report: ReportBuilder,
) -> BlackboxFlight | None:
    """The flight's SI columns from orangebox's frames (None if no frame has a time)."""
    if "time" not in columns or not rows:
        return None
    table = {name: _column(rows, k) for k, name in enumerate(columns)}
    t = table["time"]
    before = np.maximum.accumulate(np.r_[-np.inf, t[:-1]])
    keep = np.isfinite(t) & (t > before) & (t >= 0)
    if not keep.all():
        report.skip(
            "main frames (I, P)",
            "time not after the previous frame's, or before boot (damaged)",
            int((~keep).sum()),
        )
        table = {name: col[keep] for name, col in table.items()}
    firmware = str(headers.get("Firmware revision", "") or "")
    units_known = _betaflight_major(firmware) >= 4
    if not units_known:
        report.warn(
            f"firmware {firmware or 'not named in the header'!r}: the importer knows the units "
            "of Betaflight 4.x; battery and GPS fields are not converted, only the rotor speed"
        )
    poles = _motor_poles(headers, report)
    rpm = _motors(table, "eRPM")
    if rpm is None:
        report.warn(NO_ROTOR_SPEED)
    else:
        rpm = rpm * 100.0 / (poles / 2)  # the field is eRPM / 100
    volts = table.get("vbatLatest") if units_known else None
    amps = table.get("amperageLatest") if units_known else None
    for name, col in (("vbatLatest", volts), ("amperageLatest", amps)):
        if units_known and col is None:
            report.skip(name, "not in this log", 0)
    gps = {n: table[n] for n in GPS_FIELDS if n in table} if units_known else {}
    has_gps = len(gps) == len(GPS_FIELDS) and bool(np.isfinite(gps["GPS_coord[0]"]).any())
    if units_known and not has_gps:
        report.note("no GPS frames in this log: no position")
    start_text = str(headers.get("Log start datetime", "") or "")
    return BlackboxFlight(
        number=number,
        time_us=table["time"].astype(np.int64),
        rotor_rpm=rpm,
        motor_commands=_motors(table, "motor"),
        motor_output=_motor_output(headers, report),
        voltage_v=None if volts is None else volts / 100.0,
        current_a=None if amps is None else amps / 100.0,
        flight_mode=table.get("flightModeFlags", np.full(len(table["time"]), np.nan)),
        gps=gps if has_gps else None,
        params=_params(headers, volts, poles, report),
        firmware=firmware,
        start_unix_us=_start_unix_us(start_text),
        start_text=start_text,
    )


def _column(rows: Sequence[Sequence[Any]], k: int) -> np.ndarray:
    return np.array(
        [v if isinstance(v, int | float) else np.nan for v in (r[k] for r in rows)], dtype=float
    )


def _motors(table: Mapping[str, np.ndarray], base: str) -> np.ndarray | None:
    cols: list[np.ndarray] = []
    while f"{base}[{len(cols)}]" in table:
        cols.append(table[f"{base}[{len(cols)}]"])
    return np.column_stack(cols) if cols else None


def _betaflight_major(firmware: str) -> int:
    m = re.match(r"\s*Betaflight\s+(\d+)\.", firmware)
    return int(m.group(1)) if m else 0


def _motor_poles(headers: Mapping[str, Any], report: ReportBuilder) -> int:
    poles = headers.get("motor_poles")
    if isinstance(poles, int) and poles >= 2 and poles % 2 == 0:
        return poles
    report.warn(
        f"motor_poles {poles!r} in the header is not an even count of 2 or more: "
        f"{DEFAULT_MOTOR_POLES} assumed (Betaflight's default); rotor speeds scale with it"
    )
    return DEFAULT_MOTOR_POLES


def _motor_output(headers: Mapping[str, Any], report: ReportBuilder) -> tuple[float, float] | None:
    rng = headers.get("motorOutput")
    if isinstance(rng, list) and len(rng) == 2 and all(isinstance(v, int) for v in rng):
        lo, hi = float(rng[0]), float(rng[1])
        if hi > lo:
            return lo, hi
    report.warn(f"motorOutput {rng!r} in the header is no range: motor commands not sent")
    return None


def _params(
    headers: Mapping[str, Any], vbat: np.ndarray | None, poles: int, report: ReportBuilder
) -> tuple[tuple[str, float], ...]:
    """PARAM_VALUEs from the header (docs/importers.md names each and its unit)."""
    out = [("MOT_POLE_COUNT", float(poles))]
    cells = headers.get("vbatcellvoltage")
    if cells is None:  # headers that name each (the key spellings Betaflight has used)
        cells = [
            next((headers[k] for k in keys if k in headers), None)
            for keys in (
                ("vbat_min_cell_voltage", "vbatmincellvoltage"),
                ("vbat_warning_cell_voltage", "vbatwarningcellvoltage"),
                ("vbat_max_cell_voltage", "vbatmaxcellvoltage"),
            )
        ]
    if isinstance(cells, list) and len(cells) == 3 and all(isinstance(v, int) for v in cells):
        per_v = 100.0 if max(cells) > 100 else 10.0  # 4.x: 0.01 V; 3.x: 0.1 V
        names = ("VBAT_MIN_CELL_V", "VBAT_WARN_CELL_V", "VBAT_MAX_CELL_V")
        out += [(n, v / per_v) for n, v in zip(names, cells, strict=True)]
        first = vbat[np.isfinite(vbat)] if vbat is not None else np.array([])
        if len(first) and cells[2] > 0:
            count = min(8, int(first[0] / 100.0 // (cells[2] / per_v)) + 1)
            out.append(("VBAT_CELL_COUNT", float(count)))
            report.note(
                f"VBAT_CELL_COUNT {count} derived as Betaflight detects it: first vbatLatest "
                f"{first[0] / 100:.2f} V // vbat_max_cell_voltage {cells[2] / per_v:.2f} V + 1"
            )
    sensor = headers.get("currentSensor", headers.get("currentMeter"))
    if isinstance(sensor, list) and len(sensor) == 2:
        offset, scale = sensor
        out += [("IBATA_OFFSET", float(offset)), ("IBATA_SCALE", float(scale))]
        report.note(
            f"current sensor (header currentSensor): ibata_offset {offset}, ibata_scale {scale}"
        )
        if scale != DEFAULT_IBATA_SCALE:
            report.warn(
                f"the header's current-sensor scale (ibata_scale) is {scale} where Betaflight's "
                f"default is {DEFAULT_IBATA_SCALE}: the current is used as logged; if the sensor "
                "was not calibrated, currents and consumed charge may be off by that ratio"
            )
    for key in ("vbathysteresis", "vbat_hysteresis"):
        if isinstance(headers.get(key), int):
            out.append(("VBAT_HYSTERESIS_V", headers[key] / 100.0))  # 4.x: 0.01 V
            break
    for key in ("vbat_duration_for_warning", "vbatdurationforwarning"):
        if isinstance(headers.get(key), int):
            out.append(("VBAT_WARN_DURATION_S", headers[key] / 10.0))  # 0.1 s
            break
    if isinstance(headers.get("vbat_scale"), int):
        out.append(("VBAT_SCALE", float(headers["vbat_scale"])))
    return tuple(out)


def _start_unix_us(text: str) -> int | None:
    """The header's ``Log start datetime`` as Unix us; None when it is no real date (a
    flight controller without a clock logs year 0)."""
    try:
        when = datetime.fromisoformat(text.strip())
    except ValueError:
        return None
    if when.tzinfo is None:
        return None
    us = round(when.timestamp() * 1e6)
    return us if us > _PLAUSIBLE_UNIX_US else None


__all__ = [
    "DEFAULT_IBATA_SCALE",
    "DEFAULT_MOTOR_POLES",
    "GPS_FIELDS",
    "NO_ROTOR_SPEED",
    "BlackboxFlight",
    "flight_columns",
]
