"""One Betaflight blackbox flight (:class:`~uav_energy.importers.blackbox_flight.BlackboxFlight`)
-> MAVLink messages at decimated rates (``docs/importers.md``, "Betaflight blackbox").

The log's ~1-8 kHz frames are averaged over fixed windows from the first frame: 20 ms for
ESC_STATUS (mechanical rpm) and SERVO_OUTPUT_RAW (motor commands), 50 Hz; 100 ms for
BATTERY_STATUS, 10 Hz. A window's message is stamped with the time of its last frame (what
is known by then). HEARTBEAT (and SYSTEM_TIME when the header has a date) at 1 Hz;
PARAM_VALUE and the firmware as STATUSTEXT at the first frame; GLOBAL_POSITION_INT at each
new GPS value.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from uav_energy.importers import low_voltage
from uav_energy.importers.blackbox_flight import GPS_FIELDS, BlackboxFlight
from uav_energy.importers.report import Progress, ReportBuilder
from uav_energy.mavlink import encode
from uav_energy.mavlink.dialect import mav_enum
from uav_energy.mavlink.recorder import FrameRecorder

_LOW = mav_enum("MAV_BATTERY_CHARGE_STATE_LOW")
ESC_PERIOD_US = 20_000
BATTERY_PERIOD_US = 100_000
HEARTBEAT_PERIOD_US = 1_000_000
PWM_MIN_US, PWM_MAX_US = 1000.0, 2000.0
_FRAME_TYPE = {
    3: "MAV_TYPE_TRICOPTER",
    4: "MAV_TYPE_QUADROTOR",
    6: "MAV_TYPE_HEXAROTOR",
    8: "MAV_TYPE_OCTOROTOR",
}
# emission order of messages at the same time
_HEARTBEAT, _TEXT, _PARAM, _TIME, _BATTERY, _ESC, _SERVO, _GPS_ORDER = range(8)


def windows(t_us: np.ndarray, period_us: int) -> tuple[np.ndarray, np.ndarray]:
    """(first frame, one past the last) of each ``period_us`` window from the first frame
    that holds frames."""
    k = (t_us - t_us[0]) // period_us
    starts = np.flatnonzero(np.r_[True, k[1:] != k[:-1]])
    return starts, np.r_[starts[1:], len(t_us)]


def window_means(values: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """Means of ``values`` (frames, ...) over the windows from ``starts``, NaN ignored (NaN
    where a window has no finite value)."""
    finite = np.isfinite(values)
    sums = np.add.reduceat(np.where(finite, values, 0.0), starts, axis=0)
    counts = np.add.reduceat(finite.astype(float), starts, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return sums / counts


def command_pwm_us(commands: np.ndarray, motor_output: tuple[float, float]) -> np.ndarray:
    """Motor commands mapped linearly from ``motorOutput`` [lo, hi] onto 1000-2000 us,
    clamped (a stopped motor, 0 with DShot, is 1000 us, as idle is)."""
    lo, hi = motor_output
    pwm = PWM_MIN_US + (PWM_MAX_US - PWM_MIN_US) * (commands - lo) / (hi - lo)
    return np.clip(pwm, PWM_MIN_US, PWM_MAX_US)


def write_flight(
    flight: BlackboxFlight,
    disarm_reason: int | None,
    recorder: FrameRecorder,
    report: ReportBuilder,
    progress: Progress,
) -> None:
    """Emit the flight's MAVLink messages in time order through ``recorder``."""
    t = flight.time_us
    t0, t_end = int(t[0]), int(t[-1])
    offset_us = _time_base(flight, report)
    report.source_span((t0 + offset_us) * 1000, (t_end + offset_us) * 1000)
    out: list[tuple[int, int, Any]] = []
    _header_messages(flight, out)
    _heartbeats(flight, offset_us, out)
    _rotors(flight, report, out)
    _battery(flight, report, out)
    _positions(flight, out)
    if disarm_reason is not None:
        out.append(
            (t_end, _TEXT, encode.statustext(f"disarmed (Betaflight reason {disarm_reason})"))
        )
    out.sort(key=lambda item: (item[0], item[1]))
    for n, (t_us, _, msg) in enumerate(out):
        t_ns = (t_us + offset_us) * 1000
        recorder.emit_message(msg, t_ns)
        report.saw_time(t_ns)
        if n % 256 == 0:
            progress(n / len(out))


def _time_base(flight: BlackboxFlight, report: ReportBuilder) -> int:
    t0 = int(flight.time_us[0])
    if flight.start_unix_us is not None:
        offset = flight.start_unix_us - t0
        report.time_base = (
            f"header 'Log start datetime' {flight.start_text} at the first frame (time "
            f"{t0 / 1e6:.3f} s since boot); offset {offset} us"
        )
        return offset
    report.time_base = "fallback: Unix 0 + the log's clock (time since boot; no date in the header)"
    report.warn(
        f"the header has no date ('Log start datetime' {flight.start_text or 'missing'!r}: no "
        "real-time clock): log times are the time since boot counted from "
        "1970-01-01T00:00:00Z, not the real date"
    )
    return 0


def _header_messages(flight: BlackboxFlight, out: list[tuple[int, int, Any]]) -> None:
    t0 = int(flight.time_us[0])
    if flight.firmware:
        out.append((t0, _TEXT, encode.statustext(flight.firmware)))
    for i, (name, value) in enumerate(flight.params):
        out.append((t0, _PARAM, encode.param_value(name, value, i, len(flight.params))))


def _heartbeats(flight: BlackboxFlight, offset_us: int, out: list[tuple[int, int, Any]]) -> None:
    """HEARTBEAT at 1 Hz from the first frame: armed (Betaflight logs while armed),
    custom_mode = flightModeFlags; SYSTEM_TIME with each when the header has a date."""
    t = flight.time_us
    motors = 0 if flight.motor_commands is None else flight.motor_commands.shape[1]
    mav_type = mav_enum(_FRAME_TYPE.get(motors, "MAV_TYPE_QUADROTOR"))
    autopilot = mav_enum("MAV_AUTOPILOT_GENERIC")
    for t_us in range(int(t[0]), int(t[-1]) + 1, HEARTBEAT_PERIOD_US):
        i = max(0, int(np.searchsorted(t, t_us, side="right")) - 1)
        mode = flight.flight_mode[i]
        custom = int(mode) if math.isfinite(mode) and mode >= 0 else 0
        msg = encode.vehicle_heartbeat(
            mav_type=mav_type, autopilot=autopilot, custom_mode=custom, armed=True
        )
        out.append((t_us, _HEARTBEAT, msg))
        if flight.start_unix_us is not None:
            time_msg = encode.system_time(time_unix_us=t_us + offset_us, time_boot_ms=t_us // 1000)
            out.append((t_us, _TIME, time_msg))


def _rotors(flight: BlackboxFlight, report: ReportBuilder, out: list[tuple[int, int, Any]]) -> None:
    t = flight.time_us
    starts, ends = windows(t, ESC_PERIOD_US)
    stamps = t[ends - 1]
    rate = (len(t) - 1) / max((t[-1] - t[0]) / 1e6, 1e-9)
    if flight.rotor_rpm is not None:
        rpm = window_means(flight.rotor_rpm, starts)
        motors = rpm.shape[1]
        for t_us, row in zip(stamps.tolist(), rpm.tolist(), strict=True):
            for first in range(0, motors, 4):
                group = row[first : first + 4] + [0.0] * (4 - len(row[first : first + 4]))
                out.append(
                    (
                        t_us,
                        _ESC,
                        encode.esc_status(
                            index=first,
                            time_usec=t_us,
                            rpm=group,
                            voltages_v=[math.nan] * 4,
                            currents_a=[math.nan] * 4,
                        ),
                    )
                )
        report.note(
            f"ESC_STATUS rpm = mechanical rpm = eRPM field x 100 / (MOT_POLE_COUNT / 2), the "
            f"mean over {ESC_PERIOD_US // 1000} ms windows: "
            f"{1e6 / ESC_PERIOD_US:.0f} Hz from {len(t)} frames at {rate:.0f} Hz"
        )
    if flight.motor_commands is not None and flight.motor_output is not None:
        pwm = window_means(command_pwm_us(flight.motor_commands, flight.motor_output), starts)
        for t_us, row in zip(stamps.tolist(), pwm.tolist(), strict=True):
            out.append(
                (t_us, _SERVO, encode.servo_output_raw(time_usec=t_us, port=0, outputs_us=row[:16]))
            )
        lo, hi = flight.motor_output
        report.note(
            f"SERVO_OUTPUT_RAW servo1.. = motor[0..]: motorOutput {lo:g}..{hi:g} mapped "
            f"linearly onto 1000..2000 us (clamped), the mean over {ESC_PERIOD_US // 1000} ms"
        )


def _battery(
    flight: BlackboxFlight, report: ReportBuilder, out: list[tuple[int, int, Any]]
) -> None:
    if flight.voltage_v is None and flight.current_a is None:
        return
    t = flight.time_us
    n = len(t)
    starts, ends = windows(t, BATTERY_PERIOD_US)
    volts = window_means(
        flight.voltage_v if flight.voltage_v is not None else np.full(n, np.nan), starts
    )
    amps = window_means(
        flight.current_a if flight.current_a is not None else np.full(n, np.nan), starts
    )
    consumed_mah: list[float | None] = [None] * len(starts)
    if flight.current_a is not None:
        held = np.nan_to_num(flight.current_a[:-1])  # amperageLatest holds until the next frame
        charge_as = np.r_[0.0, np.cumsum(held * np.diff(t) / 1e6)]
        consumed_mah = (charge_as[ends - 1] / 3.6).tolist()
        report.note(
            f"BATTERY_STATUS current_consumed integrated from amperageLatest over every frame "
            f"(the log has no consumed-charge field): {charge_as[-1] / 3.6:.1f} mAh"
        )
    low = low_voltage_states(t[ends - 1], volts, dict(flight.params), report)
    for t_us, v, a, q, is_low in zip(
        t[ends - 1].tolist(), volts.tolist(), amps.tolist(), consumed_mah, low, strict=True
    ):
        out.append(
            (
                t_us,
                _BATTERY,
                encode.battery_status(
                    battery_id=0,
                    pack_voltage_v=v,
                    current_a=a,
                    consumed_mah=q,
                    consumed_energy_j=None,
                    remaining_pct=None,
                    charge_state=_LOW if is_low else 0,
                    as_logged=True,
                ),
            )
        )
    report.note(
        f"BATTERY_STATUS at {1e6 / BATTERY_PERIOD_US:.0f} Hz: vbatLatest (0.01 V) and "
        f"amperageLatest (0.01 A), the mean over {BATTERY_PERIOD_US // 1000} ms; remaining -1"
    )


def low_voltage_states(
    t_us: np.ndarray, volts_v: np.ndarray, params: dict[str, float], report: ReportBuilder
) -> list[bool]:
    """Betaflight's low-voltage warning per BATTERY_STATUS window
    (:func:`~uav_energy.importers.low_voltage.betaflight`, on the windows' mean voltage);
    the report says the rule and when it came on, or that the header has no warning."""
    n = len(volts_v)
    rule = low_voltage.betaflight(params)
    if rule is None or n == 0:
        report.note(
            "no low-voltage warning: the header has no warning cell voltage or no cell count"
        )
        return [False] * n
    states = [rule.update(t / 1e6, v) for t, v in zip(t_us.tolist(), volts_v.tolist(), strict=True)]
    window = f" {BATTERY_PERIOD_US // 1000} ms mean"
    report.note(
        rule.describe(float(t_us[0]) / 1e6 - BATTERY_PERIOD_US / 1e6, window)
        + ", as Betaflight warns"
    )
    return states


def _positions(flight: BlackboxFlight, out: list[tuple[int, int, Any]]) -> None:
    """GLOBAL_POSITION_INT at each new GPS value (orangebox repeats the last GPS frame in
    every main frame). Betaflight 4.x units: GPS_coord degE7, GPS_altitude 0.1 m,
    GPS_speed cm/s, GPS_ground_course 0.1 deg."""
    if flight.gps is None:
        return
    g = flight.gps
    values = np.column_stack([g[n] for n in GPS_FIELDS])
    fresh = np.isfinite(values[:, 1]) & np.r_[True, (values[1:] != values[:-1]).any(axis=1)]
    home_alt_m = None
    for i in np.flatnonzero(fresh).tolist():
        _, lat, lon, alt_dm, speed_cm_s, course_ddeg = values[i].tolist()
        alt_m = alt_dm / 10.0
        home_alt_m = alt_m if home_alt_m is None else home_alt_m
        speed, course = speed_cm_s / 100.0, math.radians(course_ddeg / 10.0)
        t_us = int(flight.time_us[i])
        out.append(
            (
                t_us,
                _GPS_ORDER,
                encode.global_position_int(
                    time_boot_ms=t_us // 1000,
                    lat_deg=lat / 1e7,
                    lon_deg=lon / 1e7,
                    alt_amsl_m=alt_m,
                    rel_alt_m=alt_m - home_alt_m,
                    vel_ned_m_s=(speed * math.cos(course), speed * math.sin(course), 0.0),
                    heading_deg=course_ddeg / 10.0,
                ),
            )
        )


__all__ = [
    "BATTERY_PERIOD_US",
    "ESC_PERIOD_US",
    "HEARTBEAT_PERIOD_US",
    "command_pwm_us",
    "window_means",
    "windows",
    "write_flight",
]
