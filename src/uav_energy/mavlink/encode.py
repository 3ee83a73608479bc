"""SI values in, MAVLink messages out: every unit conversion of the outgoing side, once.

The simulator, the monitor's publish sink and the DataFlash and ULog importers build
their telemetry here, so that a field is converted the same way wherever it is sent from;
the unit conversions themselves, with each field's clamp and "unknown" value, are in
:mod:`uav_energy.mavlink.units`. An importer turns its log's units and conventions into SI
(PX4's -1 A is an unknown current, ArduPilot's EnrgTot is Wh, ...) and passes NaN (or
None) for what the log does not say. (Mission items: :mod:`mission_protocol`.)

MAVLink units: cV, cA, mV, mAh, hJ (1e2 J), degE7, mm, cm/s, cdeg, ms/us since boot.
"Unknown" follows the message definitions: BATTERY_STATUS unused cells UINT16_MAX,
unknown temperature INT16_MAX, unknown current -1, remaining -1, time_remaining 0 = not
provided; ESC rpm saturates at UINT16_MAX; a servo output that is not there is 0 us.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from uav_energy.mavlink.dialect import mavlink
from uav_energy.mavlink.units import (
    INT16_MAX,
    INT32_MAX,
    INT32_MIN,
    UINT16_MAX,
    UINT32_MAX,
    altitude_mm,
    battery_remaining,
    cells_mv,
    clamp_int,
    consumed_count,
    current_ca,
    deg_e7,
    heading_cdeg,
    pack_cells_mv,
    servo_us,
    temperature_cdegc,
    velocity_cm_s,
    voltage_mv,
)

RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)
STATUSTEXT_BYTES = 50
SERVO_OUTPUTS = 16  # SERVO_OUTPUT_RAW servo1_raw..servo16_raw (MAVLink 2)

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


# --- vehicle state ---------------------------------------------------------------------


def vehicle_heartbeat(
    *,
    mav_type: int,
    autopilot: int,
    custom_mode: int,
    armed: bool,
    auto: bool = False,
    system_status: int | None = None,
) -> mavlink.MAVLink_message:
    """HEARTBEAT of a vehicle in a custom mode; ``system_status`` None: ACTIVE while armed,
    else STANDBY."""
    base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    if auto:
        base |= mavlink.MAV_MODE_FLAG_AUTO_ENABLED
    if armed:
        base |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    if system_status is None:
        system_status = mavlink.MAV_STATE_ACTIVE if armed else mavlink.MAV_STATE_STANDBY
    return mavlink.MAVLink_heartbeat_message(
        mav_type, autopilot, base, custom_mode, system_status, 3
    )


def heartbeat(*, armed: bool, active: bool, emergency: bool = False) -> mavlink.MAVLink_message:
    """The simulator's: a quadrotor running ArduCopter-style AUTO mode."""
    state = (
        mavlink.MAV_STATE_EMERGENCY
        if emergency
        else (mavlink.MAV_STATE_ACTIVE if active else mavlink.MAV_STATE_STANDBY)
    )
    return vehicle_heartbeat(
        mav_type=mavlink.MAV_TYPE_QUADROTOR,
        autopilot=mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
        custom_mode=COPTER_MODE_LAND if emergency else COPTER_MODE_AUTO,
        armed=armed,
        auto=True,
        system_status=state,
    )


# --- battery -----------------------------------------------------------------------------


def sys_status(
    *,
    voltage_v: float,
    current_a: float | None,
    remaining_pct: float | None,
    sensors: tuple[int, int, int] = (_SENSORS, _SENSORS, _SENSORS),
    load: int = 100,
    as_logged: bool = False,
) -> mavlink.MAVLink_message:
    """SYS_STATUS's battery fields; a charging (negative) current goes out as it is.
    ``sensors``: present, enabled, healthy; ``as_logged``: see :func:`units.current_ca`."""
    present, enabled, health = sensors
    return mavlink.MAVLink_sys_status_message(
        present,
        enabled,
        health,
        load,
        voltage_mv(voltage_v),
        current_ca(current_a, as_logged=as_logged),
        battery_remaining(remaining_pct),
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
    cell_voltages_v: Sequence[float] = (),
    pack_voltage_v: float | None = None,
    current_a: float | None,
    consumed_mah: float | None,
    consumed_energy_j: float | None,
    remaining_pct: float | None,
    time_remaining_s: float = 0.0,
    charging: bool = False,
    charge_state: int | None = None,
    temperature_c: float = math.nan,
    as_logged: bool = False,
) -> mavlink.MAVLink_message:
    """BATTERY_STATUS; ``current_a`` positive while discharging (MAVLink convention).

    The cells are ``cell_voltages_v``, or ``pack_voltage_v`` (a log's pack voltage without
    cell voltages) as :func:`units.pack_cells_mv` spreads it. ``charge_state`` None: OK,
    or CHARGING if ``charging``. ``as_logged``: see :func:`units.current_ca`."""
    cells = cells_mv(cell_voltages_v) if pack_voltage_v is None else pack_cells_mv(pack_voltage_v)
    if charge_state is None:
        charge_state = (
            mavlink.MAV_BATTERY_CHARGE_STATE_CHARGING
            if charging
            else mavlink.MAV_BATTERY_CHARGE_STATE_OK
        )
    energy_hj = None if consumed_energy_j is None else consumed_energy_j / 100.0
    return mavlink.MAVLink_battery_status_message(
        battery_id,
        mavlink.MAV_BATTERY_FUNCTION_ALL,
        mavlink.MAV_BATTERY_TYPE_LIPO,
        temperature_cdegc(temperature_c),
        cells,
        current_ca(current_a, as_logged=as_logged),
        consumed_count(consumed_mah, as_logged=as_logged),
        consumed_count(energy_hj, as_logged=as_logged),
        battery_remaining(remaining_pct),
        clamp_int(time_remaining_s, 0, INT32_MAX),
        charge_state,
        [0, 0, 0, 0],
        0,
        0,
    )


# --- rotors ------------------------------------------------------------------------------


def esc_telemetry(
    first: int,
    *,
    temperatures_c: Sequence[float],
    voltages_v: Sequence[float],
    currents_a: Sequence[float],
    total_mah: Sequence[float],
    rpm: Sequence[float],
    counts: Sequence[int],
) -> mavlink.MAVLink_message:
    """ESC_TELEMETRY_1_TO_4 (``first`` 0) or ESC_TELEMETRY_5_TO_8 (``first`` 4), four ESCs
    each; NaN goes out as 0 (the messages have no "unknown")."""
    cls = {
        0: mavlink.MAVLink_esc_telemetry_1_to_4_message,
        4: mavlink.MAVLink_esc_telemetry_5_to_8_message,
    }[first]
    return cls(
        [clamp_int(t, 0, 255) for t in temperatures_c],
        [clamp_int(v * 100.0, 0, UINT16_MAX) for v in voltages_v],
        [clamp_int(i * 100.0, 0, UINT16_MAX) for i in currents_a],
        [clamp_int(q, 0, UINT16_MAX) for q in total_mah],
        [clamp_int(r, 0, UINT16_MAX) for r in rpm],
        [c % (UINT16_MAX + 1) for c in counts],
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
    rpm = [abs(v) * RPM_PER_RAD_S * p for v, p in zip(speeds_rad_s, pole_pairs, strict=True)]
    return esc_telemetry(
        0,
        temperatures_c=temperatures_c,
        voltages_v=voltages_v,
        currents_a=currents_a,
        total_mah=total_mah,
        rpm=rpm,
        counts=counts,
    )


def esc_status(
    *,
    index: int,
    time_usec: int,
    rpm: Sequence[float],
    voltages_v: Sequence[float],
    currents_a: Sequence[float],
) -> mavlink.MAVLink_message:
    """ESC_STATUS of the four ESCs from ``index``; an unknown rpm (NaN) is 0."""
    return mavlink.MAVLink_esc_status_message(
        index,
        time_usec,
        [clamp_int(r, INT32_MIN, INT32_MAX, unknown=0) for r in rpm],
        [float(v) for v in voltages_v],
        [float(i) for i in currents_a],
    )


def esc_info(
    *,
    index: int,
    time_usec: int,
    counter: float,
    count: int,
    connection_type: float,
    present: int,
    error_counts: Sequence[float],
    temperatures_c: Sequence[float],
) -> mavlink.MAVLink_message:
    """ESC_INFO of the four ESCs from ``index``; ``present`` is the ``info`` bitmask of the
    ESCs there. No failure flags; unknown counts are 0, unknown temperatures INT16_MAX."""
    return mavlink.MAVLink_esc_info_message(
        index,
        time_usec,
        clamp_int(counter, 0, UINT16_MAX, unknown=0),
        count,
        clamp_int(connection_type, 0, 255, unknown=0),
        present,
        [0, 0, 0, 0],
        [clamp_int(e, 0, UINT32_MAX, unknown=0) for e in error_counts],
        [temperature_cdegc(t) for t in temperatures_c],
    )


def servo_output_raw(
    *, time_usec: int, port: int, outputs_us: Sequence[float]
) -> mavlink.MAVLink_message:
    """SERVO_OUTPUT_RAW of one output port: ``outputs_us[k]`` is output k + 1 (of port
    ``port``: outputs 1-16 are port 0 on ArduPilot; PX4 numbers a port by its
    actuator_outputs instance) in us; a missing or NaN output is 0 (unused), more than
    16 are cut. ``time_usec`` (since boot) wraps at 2^32 as the field does."""
    values = [servo_us(v) for v in list(outputs_us)[:SERVO_OUTPUTS]]
    values += [0] * (SERVO_OUTPUTS - len(values))
    return mavlink.MAVLink_servo_output_raw_message(
        time_usec & 0xFFFFFFFF, clamp_int(port, 0, 255), *values
    )


def rpm(rpm1: float, rpm2: float) -> mavlink.MAVLink_message:
    """ArduPilot RPM: two rpm sensors (negative: none)."""
    return mavlink.MAVLink_rpm_message(rpm1, rpm2)


# --- position ------------------------------------------------------------------------------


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
    """GLOBAL_POSITION_INT; an unknown heading (None or NaN) is UINT16_MAX."""
    hdg = UINT16_MAX if heading_deg is None else heading_cdeg(heading_deg)
    return mavlink.MAVLink_global_position_int_message(
        time_boot_ms & 0xFFFFFFFF,
        deg_e7(lat_deg),
        deg_e7(lon_deg),
        altitude_mm(alt_amsl_m),
        altitude_mm(rel_alt_m),
        *[velocity_cm_s(v) for v in vel_ned_m_s],
        hdg,
    )


def local_position_ned(
    *, time_boot_ms: int, pos_ned_m: Sequence[float], vel_ned_m_s: Sequence[float]
) -> mavlink.MAVLink_message:
    return mavlink.MAVLink_local_position_ned_message(
        time_boot_ms & 0xFFFFFFFF, *pos_ned_m, *vel_ned_m_s
    )


def gps_raw_int(
    *,
    time_usec: int,
    fix_type: float,
    lat_deg: float,
    lon_deg: float,
    alt_amsl_m: float,
    hdop: float,
    vdop: float,
    speed_m_s: float,
    course_deg: float,
    satellites: float,
    alt_ellipsoid_m: float = 0.0,
    h_acc_m: float = math.nan,
    v_acc_m: float = math.nan,
    speed_acc_m_s: float = math.nan,
) -> mavlink.MAVLink_message:
    """GPS_RAW_INT; unknown (NaN): dops and speed UINT16_MAX, course UINT16_MAX,
    satellites 255, accuracies 0, fix type 0 (no GPS)."""

    def centi(x: float) -> int:  # eph, epv, vel: uint16, UINT16_MAX unknown
        return clamp_int(float(x) * 100.0, 0, UINT16_MAX - 1, unknown=UINT16_MAX)

    def milli(x: float) -> int:  # h_acc, v_acc, vel_acc: uint32, 0 unknown
        return clamp_int(float(x) * 1000.0, 0, UINT32_MAX, unknown=0)

    return mavlink.MAVLink_gps_raw_int_message(
        time_usec,
        clamp_int(fix_type, 0, 8, unknown=0),
        deg_e7(lat_deg),
        deg_e7(lon_deg),
        altitude_mm(alt_amsl_m),
        centi(hdop),
        centi(vdop),
        centi(speed_m_s),
        heading_cdeg(course_deg),
        clamp_int(satellites, 0, 254, unknown=255),
        altitude_mm(alt_ellipsoid_m),
        milli(h_acc_m),
        milli(v_acc_m),
        milli(speed_acc_m_s),
    )


HIGHRES_IMU_ACCEL = 0b111
"""HIGHRES_IMU fields_updated: the accelerations (bits 0-2) only."""


def highres_imu(*, time_usec: int, accel_m_s2: Sequence[float]) -> mavlink.MAVLink_message:
    """HIGHRES_IMU with the accelerometer's specific force (body frame, m/s^2; about
    (0, 0, -9.81) at rest) and nothing else (``fields_updated`` says so)."""
    x, y, z = (float(a) for a in accel_m_s2)
    return mavlink.MAVLink_highres_imu_message(
        time_usec, x, y, z, *([0.0] * 10), HIGHRES_IMU_ACCEL, 0
    )


def attitude(
    *, time_boot_ms: int, roll_rad: float, pitch_rad: float, yaw_rad: float = 0.0
) -> mavlink.MAVLink_message:
    return mavlink.MAVLink_attitude_message(
        time_boot_ms & 0xFFFFFFFF, roll_rad, pitch_rad, yaw_rad, 0.0, 0.0, 0.0
    )


def wind(*, velocity_enu_m_s: Sequence[float]) -> mavlink.MAVLink_message:
    """ArduPilot WIND: direction the wind comes FROM (deg, 0 = north), horizontal speed, vertical speed."""
    e, n, u = velocity_enu_m_s
    speed = math.hypot(e, n)
    from_deg = (math.degrees(math.atan2(-e, -n)) + 360.0) % 360.0 if speed > 0 else 0.0
    return mavlink.MAVLink_wind_message(from_deg, speed, u)


def wind_cov(
    *, time_usec: int, wind_ned_m_s: Sequence[float], var_horiz: float, var_vert: float = math.nan
) -> mavlink.MAVLink_message:
    """WIND_COV: where the air moves (north, east, down), its variances; no altitude or
    accuracies (NaN, 0)."""
    north, east, down = wind_ned_m_s
    return mavlink.MAVLink_wind_cov_message(
        time_usec, north, east, down, var_horiz, var_vert, math.nan, 0.0, 0.0
    )


def home_position(
    *,
    lat_deg: float,
    lon_deg: float,
    alt_amsl_m: float,
    time_us: int,
    pos_ned_m: Sequence[float] = (0.0, 0.0, 0.0),
    yaw_rad: float = 0.0,
) -> mavlink.MAVLink_message:
    """HOME_POSITION: where home is, and the local position of home (``pos_ned_m``) facing
    ``yaw_rad`` (NaN: north)."""
    half = 0.0 if math.isnan(yaw_rad) else yaw_rad / 2.0
    return mavlink.MAVLink_home_position_message(
        deg_e7(lat_deg),
        deg_e7(lon_deg),
        altitude_mm(alt_amsl_m),
        *pos_ned_m,
        [math.cos(half), 0.0, 0.0, math.sin(half)],
        0.0,
        0.0,
        0.0,
        time_us,
    )


def gps_global_origin(
    *, lat_deg: float, lon_deg: float, alt_amsl_m: float, time_us: int
) -> mavlink.MAVLink_message:
    return mavlink.MAVLink_gps_global_origin_message(
        deg_e7(lat_deg), deg_e7(lon_deg), altitude_mm(alt_amsl_m), time_us
    )


# --- mission, time, parameters, text -----------------------------------------------------


def mission_current(*, seq: int, total: int, active: bool) -> mavlink.MAVLink_message:
    state = mavlink.MISSION_STATE_ACTIVE if active else mavlink.MISSION_STATE_COMPLETE
    return mavlink.MAVLink_mission_current_message(seq, total, state, 1)


def mission_item_reached(seq: int) -> mavlink.MAVLink_message:
    return mavlink.MAVLink_mission_item_reached_message(seq)


def system_time(*, time_unix_us: int, time_boot_ms: int) -> mavlink.MAVLink_message:
    return mavlink.MAVLink_system_time_message(time_unix_us, time_boot_ms & 0xFFFFFFFF)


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
    """STATUSTEXT of the first ``STATUSTEXT_BYTES`` bytes of ``text`` (UTF-8)."""
    return mavlink.MAVLink_statustext_message(severity, text.encode()[:STATUSTEXT_BYTES], 0, 0)


def timesync(tc1: int, ts1: int) -> mavlink.MAVLink_message:
    return mavlink.MAVLink_timesync_message(tc1, ts1)


__all__ = [
    "COPTER_MODE_AUTO",
    "COPTER_MODE_LAND",
    "INT16_MAX",
    "RPM_PER_RAD_S",
    "SERVO_OUTPUTS",
    "STATUSTEXT_BYTES",
    "UINT16_MAX",
    "attitude",
    "autopilot_version",
    "battery_status",
    "command_ack",
    "current_ca",
    "esc_info",
    "esc_status",
    "esc_telemetry",
    "esc_telemetry_1_to_4",
    "global_position_int",
    "gps_global_origin",
    "gps_raw_int",
    "heartbeat",
    "home_position",
    "local_position_ned",
    "mission_current",
    "mission_item_reached",
    "named_value_float",
    "param_value",
    "rpm",
    "servo_output_raw",
    "statustext",
    "sys_status",
    "system_time",
    "timesync",
    "vehicle_heartbeat",
    "wind",
    "wind_cov",
]
