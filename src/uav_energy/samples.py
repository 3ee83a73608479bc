"""Typed samples: what every source (MCAP replay, live MAVLink, importers) yields, in SI.

Replay and live produce the same samples from the same frames, so nothing downstream can
tell them apart. Every sample carries ``time_ns``: the source time in Unix epoch
nanoseconds (the MCAP log_time, or the receive time of a live frame), and the system id it
came from. NaN means "unknown" (MAVLink's sentinels are turned into NaN at decode).
"""

from __future__ import annotations

from dataclasses import dataclass

from uav_energy.missions.items import MissionItem
from uav_energy.records import fast_init

Vec3 = tuple[float, float, float]


@fast_init
@dataclass(frozen=True)
class RotorSample:
    """Rotor speeds of one ESC group (mechanical rad/s; NaN where unknown), from
    ESC_TELEMETRY_1_TO_4/5_TO_8, ESC_STATUS, RPM or RAW_RPM."""

    time_ns: int
    system_id: int
    first_index: int
    speeds_rad_s: tuple[float, ...]
    currents_a: tuple[float, ...] = ()
    voltages_v: tuple[float, ...] = ()
    source: str = ""


@fast_init
@dataclass(frozen=True)
class BatterySample:
    """What the vehicle measures of a pack: BATTERY_STATUS or SYS_STATUS (NaN = not sent).
    ``current_a`` is positive while discharging (MAVLink convention)."""

    time_ns: int
    system_id: int
    battery_id: int
    voltage_v: float
    current_a: float
    consumed_as: float
    consumed_energy_j: float
    remaining_fraction: float
    source: str = ""
    charge_state: int = 0
    """MAV_BATTERY_CHARGE_STATE: 0 not said, 1 ok, 2 low, 3 critical, 4 emergency, 5 failed,
    6 unhealthy, 7 charging (the vehicle's own failsafe levels)."""


@fast_init
@dataclass(frozen=True)
class PositionSample:
    """Local ENU position (m) relative to home and velocity (m/s), from LOCAL_POSITION_NED,
    or geodetic from GLOBAL_POSITION_INT (converted with the home origin when known)."""

    time_ns: int
    system_id: int
    position_m: Vec3 | None
    velocity_m_s: Vec3 | None
    lat_deg: float = float("nan")
    lon_deg: float = float("nan")
    rel_alt_m: float = float("nan")
    source: str = ""


@fast_init
@dataclass(frozen=True)
class HomeSample:
    time_ns: int
    system_id: int
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float


@fast_init
@dataclass(frozen=True)
class WindSample:
    """Wind velocity the air moves with (ENU, m/s)."""

    time_ns: int
    system_id: int
    velocity_m_s: Vec3


@fast_init
@dataclass(frozen=True)
class MissionItemSample:
    time_ns: int
    system_id: int
    item: MissionItem
    count: int | None = None


@fast_init
@dataclass(frozen=True)
class MissionListSample:
    """A whole mission (downloaded with the mission protocol, or from a .plan)."""

    time_ns: int
    system_id: int
    items: tuple[MissionItem, ...]


@fast_init
@dataclass(frozen=True)
class MissionProgressSample:
    """MISSION_CURRENT (current seq) or MISSION_ITEM_REACHED (reached seq)."""

    time_ns: int
    system_id: int
    current_seq: int | None = None
    reached_seq: int | None = None
    total: int | None = None


@fast_init
@dataclass(frozen=True)
class HeartbeatSample:
    time_ns: int
    system_id: int
    component_id: int
    vehicle_type: int
    autopilot: int
    system_status: int
    base_mode: int = 0
    """MAV_MODE_FLAG bits; 128 (SAFETY_ARMED) while the motors are armed (0: not said)."""


@fast_init
@dataclass(frozen=True)
class TimeSample:
    """SYSTEM_TIME: the vehicle's Unix clock against its boot clock."""

    time_ns: int
    system_id: int
    unix_us: int
    boot_ms: int


@fast_init
@dataclass(frozen=True)
class ParamSample:
    """PARAM_VALUE: one of the vehicle's parameters (a capacity, a failsafe threshold)."""

    time_ns: int
    system_id: int
    name: str
    value: float


@fast_init
@dataclass(frozen=True)
class MotorCommandSample:
    """SERVO_OUTPUT_RAW: the outputs of one port in microseconds (NaN where unused, 0 on
    the wire); which of them drive motors, and their range, the vehicle's parameters say."""

    time_ns: int
    system_id: int
    port: int
    pwm_us: tuple[float, ...]


@fast_init
@dataclass(frozen=True)
class ImuSample:
    """The accelerometer's specific force (m/s^2, body frame forward-right-down: about
    (0, 0, -9.81) in a hover), from HIGHRES_IMU or SCALED_IMU."""

    time_ns: int
    system_id: int
    specific_force_m_s2: Vec3


CAPACITY_PARAMS = ("BATT_CAPACITY", "BAT1_CAPACITY", "BAT_CAPACITY")
"""A vehicle's first-pack capacity parameter in mAh: ArduPilot, PX4 (newer, older; -1 is
unset). A live link asks for them; the monitor reads them as the pack's drawable charge."""


RESERVE_PARAMS = (
    "BAT_LOW_THR",
    "BAT_CRIT_THR",
    "BAT_EMERGEN_THR",
    "COM_LOW_BAT_ACT",
    "BATT_LOW_MAH",
    "BATT_CRT_MAH",
    "BATT_LOW_VOLT",
    "BATT_CRT_VOLT",
    "BATT_FS_LOW_ACT",
    "BATT_FS_CRT_ACT",
)
"""The vehicle's battery failsafe parameters (PX4, ArduPilot): the low threshold is the
monitor's default reserve (:mod:`uav_energy.estimator.reserve`)."""

MOTOR_OUTPUT_PARAMS = (
    "MOT_PWM_MIN",
    "MOT_PWM_MAX",
    "RC3_MIN",
    "RC3_MAX",
    "PWM_MAIN_MIN",
    "PWM_MAIN_MAX",
    "PWM_MIN",
    "PWM_MAX",
    *(f"SERVO{n}_FUNCTION" for n in range(1, 9)),
)
"""Which outputs drive motors and over what range (the motor-command rung,
:mod:`uav_energy.estimator.command_speeds`)."""

VEHICLE_PARAMS = CAPACITY_PARAMS + RESERVE_PARAMS + MOTOR_OUTPUT_PARAMS
"""What a live link asks the vehicle for (a log holds them all)."""


Sample = (
    RotorSample
    | BatterySample
    | PositionSample
    | HomeSample
    | WindSample
    | MissionItemSample
    | MissionListSample
    | MissionProgressSample
    | HeartbeatSample
    | TimeSample
    | ParamSample
    | MotorCommandSample
    | ImuSample
)
