"""SI values in, MAVLink messages out: every unit conversion of the outgoing side, once.

MAVLink units: cV, cA, mV, mAh, hJ (1e2 J), degE7, mm, cm/s, cdeg, ms/us since boot.
"Unknown" sentinels follow the message definitions: BATTERY_STATUS unused cells
UINT16_MAX, unknown temperature INT16_MAX, unknown current -1, time_remaining 0 = not
provided; ESC rpm saturates at UINT16_MAX.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from uav_energy.mavlink.dialect import mavlink

UINT16_MAX = 65535
INT16_MAX = 32767
RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)

# SYS_STATUS sensor bits we report present/enabled/healthy.
_SENSORS = (
    mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO
    | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
    | mavlink.MAV_SYS_STATUS_SENSOR_GPS
    | mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    | mavlink.MAV_SYS_STATUS_SENSOR_BATTERY
    | mavlink.MAV_SYS_STATUS_GEOFENCE
)
COPTER_MODE_AUTO = 3
COPTER_MODE_LAND = 9


def _clamp_int(x: float, lo: int, hi: int) -> int:
    if not math.isfinite(x):
        return hi if x > 0 else lo
    return max(lo, min(hi, round(x)))


def heartbeat(*, armed: bool, active: bool, emergency: bool = False) -> mavlink.MAVLink_message:
    """A quadrotor running ArduCopter-style AUTO mode."""
    base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_AUTO_ENABLED
    if armed:
        base |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    state = (
        mavlink.MAV_STATE_EMERGENCY
        if emergency
        else (mavlink.MAV_STATE_ACTIVE if active else mavlink.MAV_STATE_STANDBY)
    )
    mode = COPTER_MODE_LAND if emergency else COPTER_MODE_AUTO
    return mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, base, mode, state, 3
    )


def current_ca(current_a: float | None) -> int:
    """A battery current in cA for SYS_STATUS/BATTERY_STATUS: positive discharging, negative
    charging; None or NaN is "not measured" (-1), so a measured -0.01 A goes out as 0."""
    if current_a is None or math.isnan(current_a):
        return -1
    ca = _clamp_int(current_a * 100.0, -INT16_MAX, INT16_MAX)
    return 0 if ca == -1 else ca


def measured_count(value: float) -> int:
    """A pack's consumed mAh or hJ for BATTERY_STATUS (int32): -1 means "not provided", so a
    pack that took in 1 mAh (or hJ) more than it gave goes out as 0 (as :func:`current_ca`)."""
    count = _clamp_int(value, -(2**31), 2**31 - 1)
    return 0 if count == -1 else count


def sys_status(
    *, voltage_v: float, current_a: float | None, remaining_pct: float
) -> mavlink.MAVLink_message:
    """SYS_STATUS's battery fields; a charging (negative) current goes out as it is."""
    return mavlink.MAVLink_sys_status_message(
        _SENSORS,
        _SENSORS,
        _SENSORS,
        100,
        _clamp_int(voltage_v * 1000.0, 0, UINT16_MAX - 1),
        current_ca(current_a),
        _clamp_int(remaining_pct, 0, 100),
        0,
        0,
        0,
        0,
        0,
        0,
    )


def battery_status(
    *,
    battery_id: int,
    cell_voltages_v: Sequence[float],
    current_a: float | None,
    consumed_mah: float,
    consumed_energy_j: float,
    remaining_pct: float,
    time_remaining_s: float = 0.0,
    charging: bool = False,
) -> mavlink.MAVLink_message:
    """BATTERY_STATUS; ``current_a`` positive while discharging (MAVLink convention)."""
    cells = [_clamp_int(v * 1000.0, 0, UINT16_MAX - 1) for v in cell_voltages_v][:10]
    cells += [UINT16_MAX] * (10 - len(cells))
    state = (
        mavlink.MAV_BATTERY_CHARGE_STATE_CHARGING
        if charging
        else mavlink.MAV_BATTERY_CHARGE_STATE_OK
    )
    return mavlink.MAVLink_battery_status_message(
        battery_id,
        mavlink.MAV_BATTERY_FUNCTION_ALL,
        mavlink.MAV_BATTERY_TYPE_LIPO,
        INT16_MAX,
        cells,
        current_ca(current_a),
        measured_count(consumed_mah),
        measured_count(consumed_energy_j / 100.0),
        _clamp_int(remaining_pct, 0, 100),
        _clamp_int(time_remaining_s, 0, 2**31 - 1),
        state,
        [0, 0, 0, 0],
        0,
        0,
    )


def esc_telemetry_1_to_4(
    *,
    speeds_rad_s: Sequence[float],
    currents_a: Sequence[float],
    voltages_v: Sequence[float],
    total_mah: Sequence[float],
    counts: Sequence[int],
    pole_pairs: Sequence[int] = (1, 1, 1, 1),
    temperatures_c: Sequence[float] = (0, 0, 0, 0),
) -> mavlink.MAVLink_message:
    """ESC_TELEMETRY_1_TO_4; rpm is electrical rpm = mechanical rpm x pole pairs (1 = mechanical)."""
    rpm = [
        _clamp_int(abs(v) * RPM_PER_RAD_S * p, 0, UINT16_MAX)
        for v, p in zip(speeds_rad_s, pole_pairs, strict=True)
    ]
    return mavlink.MAVLink_esc_telemetry_1_to_4_message(
        [_clamp_int(t, 0, 255) for t in temperatures_c],
        [_clamp_int(v * 100.0, 0, UINT16_MAX) for v in voltages_v],
        [_clamp_int(i * 100.0, 0, UINT16_MAX) for i in currents_a],
        [_clamp_int(q, 0, UINT16_MAX) for q in total_mah],
        rpm,
        [c % (UINT16_MAX + 1) for c in counts],
    )


def global_position_int(
    *,
    time_boot_ms: int,
    lat_deg: float,
    lon_deg: float,
    alt_amsl_m: float,
    rel_alt_m: float,
    vel_ned_m_s: Sequence[float],
    heading_deg: float | None = None,
) -> mavlink.MAVLink_message:
    hdg = UINT16_MAX if heading_deg is None else _clamp_int((heading_deg % 360.0) * 100.0, 0, 35999)
    return mavlink.MAVLink_global_position_int_message(
        time_boot_ms & 0xFFFFFFFF,
        _clamp_int(lat_deg * 1e7, -900000000, 900000000),
        _clamp_int(lon_deg * 1e7, -1800000000, 1800000000),
        _clamp_int(alt_amsl_m * 1000.0, -(2**31), 2**31 - 1),
        _clamp_int(rel_alt_m * 1000.0, -(2**31), 2**31 - 1),
        *[_clamp_int(v * 100.0, -INT16_MAX, INT16_MAX) for v in vel_ned_m_s],
        hdg,
    )


def local_position_ned(
    *, time_boot_ms: int, pos_ned_m: Sequence[float], vel_ned_m_s: Sequence[float]
) -> mavlink.MAVLink_message:
    return mavlink.MAVLink_local_position_ned_message(
        time_boot_ms & 0xFFFFFFFF, *pos_ned_m, *vel_ned_m_s
    )


def attitude(
    *, time_boot_ms: int, roll_rad: float, pitch_rad: float, yaw_rad: float = 0.0
) -> mavlink.MAVLink_message:
    return mavlink.MAVLink_attitude_message(
        time_boot_ms & 0xFFFFFFFF, roll_rad, pitch_rad, yaw_rad, 0.0, 0.0, 0.0
    )


def mission_current(*, seq: int, total: int, active: bool) -> mavlink.MAVLink_message:
    state = mavlink.MISSION_STATE_ACTIVE if active else mavlink.MISSION_STATE_COMPLETE
    return mavlink.MAVLink_mission_current_message(seq, total, state, 1)


def mission_item_reached(seq: int) -> mavlink.MAVLink_message:
    return mavlink.MAVLink_mission_item_reached_message(seq)


def wind(*, velocity_enu_m_s: Sequence[float]) -> mavlink.MAVLink_message:
    """ArduPilot WIND: direction the wind comes FROM (deg, 0 = north), horizontal speed, vertical speed."""
    e, n, u = velocity_enu_m_s
    speed = math.hypot(e, n)
    from_deg = (math.degrees(math.atan2(-e, -n)) + 360.0) % 360.0 if speed > 0 else 0.0
    return mavlink.MAVLink_wind_message(from_deg, speed, u)


def system_time(*, time_unix_us: int, time_boot_ms: int) -> mavlink.MAVLink_message:
    return mavlink.MAVLink_system_time_message(time_unix_us, time_boot_ms & 0xFFFFFFFF)


def home_position(
    *, lat_deg: float, lon_deg: float, alt_amsl_m: float, time_us: int
) -> mavlink.MAVLink_message:
    return mavlink.MAVLink_home_position_message(
        round(lat_deg * 1e7),
        round(lon_deg * 1e7),
        round(alt_amsl_m * 1000.0),
        0.0,
        0.0,
        0.0,
        [1.0, 0.0, 0.0, 0.0],
        0.0,
        0.0,
        0.0,
        time_us,
    )


def autopilot_version(uid: int = 0x55AE) -> mavlink.MAVLink_message:
    caps = mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT | mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    return mavlink.MAVLink_autopilot_version_message(
        caps, 0x01000000, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, uid, [0] * 18
    )


def command_ack(
    command: int, result: int, target_system: int, target_component: int
) -> mavlink.MAVLink_message:
    return mavlink.MAVLink_command_ack_message(
        command, result, 0, 0, target_system, target_component
    )


def param_value(name: str, value: float, index: int, count: int) -> mavlink.MAVLink_message:
    return mavlink.MAVLink_param_value_message(
        name.encode()[:16], float(value), mavlink.MAV_PARAM_TYPE_REAL32, count, index
    )


def named_value_float(*, time_boot_ms: int, name: str, value: float) -> mavlink.MAVLink_message:
    return mavlink.MAVLink_named_value_float_message(
        time_boot_ms & 0xFFFFFFFF, name.encode()[:10], float(value)
    )


def statustext(text: str, severity: int = 6) -> mavlink.MAVLink_message:
    return mavlink.MAVLink_statustext_message(severity, text.encode()[:50], 0, 0)


def timesync(tc1: int, ts1: int) -> mavlink.MAVLink_message:
    return mavlink.MAVLink_timesync_message(tc1, ts1)
