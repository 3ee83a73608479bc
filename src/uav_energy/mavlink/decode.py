"""MAVLink messages in, typed SI samples out: every conversion of the incoming side, once.

Units converted here: cV/mV -> V, cA -> A, mAh -> As, hJ -> J, degE7 -> deg, mm -> m,
cm/s -> m/s, NED -> ENU, (e)rpm -> mechanical rad/s (``pole_pairs``). MAVLink's "unknown"
sentinels (UINT16_MAX, -1, INT16_MAX, NaN) become NaN, never a number. Values that cannot be
true (rotor speeds above ``max_plausible_rad_s``, negative voltages) become NaN too, and
every such rejection is counted by message type and reason in :attr:`Decoder.rejects`.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Sequence
from operator import itemgetter
from typing import Any

from uav_energy.errors import InputError
from uav_energy.mavlink.dialect import mavlink
from uav_energy.mavlink.fastpath import TAKES, unpack_frame, wire_slices
from uav_energy.mavlink.mission_protocol import message_to_item
from uav_energy.samples import (
    BatterySample,
    HeartbeatSample,
    HomeSample,
    ImuSample,
    MissionItemSample,
    MissionProgressSample,
    MotorCommandSample,
    ParamSample,
    PositionSample,
    RotorSample,
    Sample,
    TimeSample,
    WindSample,
)

NAN = float("nan")
UINT16_MAX = 65535
INT16_MAX = 32767
RAD_S_PER_RPM = 2.0 * math.pi / 60.0
MILLI_G_M_S2 = 9.80665e-3
"""SCALED_IMU's accelerations are in mG."""
MAV_TYPE_GCS = 6


def _wire_fields(cls: Any, *names: str) -> Callable[[tuple[Any, ...]], tuple[Any, ...]]:
    """The fields ``names`` of message ``cls`` from unpack_frame's values, in that order:
    a scalar as its value, an array as the tuple of its values."""
    where = wire_slices(cls.id)
    arrays = dict(zip(cls.ordered_fieldnames, cls.array_lengths, strict=True))  # wire order
    return itemgetter(*(where[n] if arrays[n] else where[n].start for n in names))


_ESC_WIRE = {
    cls.id: (cls.msgname, first, *(wire_slices(cls.id)[n] for n in ("rpm", "current", "voltage")))
    for cls, first in (
        (mavlink.MAVLink_esc_telemetry_1_to_4_message, 0),
        (mavlink.MAVLink_esc_telemetry_5_to_8_message, 4),
    )
}
"""ESC telemetry, the bulk of a log: message id -> (type, first rotor index, where its rpm,
current and voltage lie), read by slicing (a little cheaper than :func:`_wire_fields`)."""
_GLOBAL_POSITION = mavlink.MAVLink_global_position_int_message
_global_position_values = _wire_fields(
    _GLOBAL_POSITION, "lat", "lon", "relative_alt", "vx", "vy", "vz"
)
_LOCAL_POSITION = mavlink.MAVLink_local_position_ned_message
_local_position_values = _wire_fields(_LOCAL_POSITION, "x", "y", "z", "vx", "vy", "vz")
_BATTERY = mavlink.MAVLink_battery_status_message
_battery_values = _wire_fields(
    _BATTERY,
    "id",
    "voltages",
    "voltages_ext",
    "current_battery",
    "current_consumed",
    "energy_consumed",
    "battery_remaining",
    "charge_state",
)
_SYS_STATUS = mavlink.MAVLink_sys_status_message
_sys_status_values = _wire_fields(
    _SYS_STATUS, "voltage_battery", "current_battery", "battery_remaining"
)
_NOT_ON_THE_WIRE: Any = object()


def _nan_if(value: float, *sentinels: float) -> float:
    v = float(value)
    if not math.isfinite(v) or v in sentinels:
        return NAN
    return v


class Decoder:
    """Stateless per message except for counters. ``pole_pairs``: ESC rpm fields are
    electrical rpm = mechanical x pole pairs (1 = already mechanical)."""

    def __init__(self, *, pole_pairs: int = 1, max_plausible_rad_s: float = 5000.0) -> None:
        if pole_pairs < 1:
            raise ValueError(f"pole pairs must be >= 1, got {pole_pairs}")
        self.pole_pairs = pole_pairs
        self.max_plausible_rad_s = max_plausible_rad_s
        self.rejects: Counter[str] = Counter()
        self.decoded: Counter[str] = Counter()
        self._handlers: dict[str, Callable[[Any, int], list[Sample]]] = {
            "ESC_TELEMETRY_1_TO_4": lambda m, t: self._esc_telemetry(m, t, 0),
            "ESC_TELEMETRY_5_TO_8": lambda m, t: self._esc_telemetry(m, t, 4),
            "ESC_STATUS": self._esc_status,
            "RPM": self._rpm,
            "RAW_RPM": self._raw_rpm,
            "BATTERY_STATUS": self._battery_status,
            "SYS_STATUS": self._sys_status,
            "GLOBAL_POSITION_INT": self._global_position,
            "LOCAL_POSITION_NED": self._local_position,
            "HOME_POSITION": self._home,
            "WIND": self._wind,
            "WIND_COV": self._wind_cov,
            "MISSION_ITEM_INT": self._mission_item,
            "MISSION_ITEM": self._mission_item,
            "MISSION_CURRENT": self._mission_current,
            "MISSION_COUNT": self._mission_count,
            "MISSION_ITEM_REACHED": self._mission_reached,
            "HEARTBEAT": self._heartbeat,
            "SYSTEM_TIME": self._system_time,
            "PARAM_VALUE": self._param_value,
            "SERVO_OUTPUT_RAW": self._servo_output,
            "HIGHRES_IMU": self._highres_imu,
            "SCALED_IMU": self._scaled_imu,
        }
        # message id -> samples from a frame's unpacked values (decode_wire); None: a type
        # the monitor does not use (ATTITUDE...), whose frames give no samples
        self._wire: dict[int, Callable[[tuple[Any, ...], int, int], list[Sample]] | None] = {
            msg_id: None
            for msg_id in TAKES
            if mavlink.mavlink_map[msg_id].msgname not in self._handlers
        }
        for msg_id, spec in _ESC_WIRE.items():
            self._wire[msg_id] = self._esc_wire(*spec)
        self._wire[_GLOBAL_POSITION.id] = self._global_position_wire
        self._wire[_LOCAL_POSITION.id] = self._local_position_wire
        self._wire[_BATTERY.id] = self._battery_status_wire
        self._wire[_SYS_STATUS.id] = self._sys_status_wire

    def decode(self, msg: Any, time_ns: int) -> list[Sample]:
        """Samples from one pymavlink message (empty for types the monitor does not use)."""
        kind = msg.get_type()
        handler = self._handlers.get(kind)
        if handler is None:
            return []
        try:
            out = handler(msg, time_ns)
        except (AttributeError, TypeError, ValueError, IndexError, InputError) as err:
            # InputError: a mission item that is no mission item (a latitude of 512 deg)
            self.rejects[f"{kind}: malformed ({type(err).__name__})"] += 1
            return []
        self.decoded[kind] += 1
        return out

    # --- rotors -------------------------------------------------------------------------
    def _speed(self, kind: str, rpm: float, electrical: bool) -> float:
        if not math.isfinite(rpm):
            return NAN
        w = abs(rpm) * RAD_S_PER_RPM / (self.pole_pairs if electrical else 1)
        if w > self.max_plausible_rad_s:
            self.rejects[f"{kind}: implausible rpm {rpm:g}"] += 1
            return NAN
        return w

    def _esc_telemetry(self, m: Any, t: int, first: int) -> list[Sample]:
        return self._esc_group(
            t, m.get_srcSystem(), first, m.get_type(), m.rpm, m.current, m.voltage
        )

    def _esc_group(
        self,
        t: int,
        system_id: int,
        first: int,
        kind: str,
        rpm: Sequence[int],
        current: Sequence[int],
        voltage: Sequence[int],
    ) -> list[Sample]:
        """ESC_TELEMETRY_x_TO_y's fields (erpm, cA, cV; UINT16_MAX unknown, and a voltage
        of 0) as a sample."""
        # _speed of each (uint16) erpm, written out for the plausible ones (4 of 4, almost
        # always): for r > 0, r * RAD_S_PER_RPM / pole pairs is what _speed computes
        pole_pairs, limit = self.pole_pairs, self.max_plausible_rad_s
        speeds = tuple(
            [
                NAN
                if r == UINT16_MAX
                else (
                    w
                    if 0.0 < (w := r * RAD_S_PER_RPM / pole_pairs) <= limit
                    else self._speed(kind, float(r), True)
                )
                for r in rpm
            ]
        )
        currents = tuple([NAN if c == UINT16_MAX else c / 100.0 for c in current])
        volts = tuple([NAN if v in (0, UINT16_MAX) else v / 100.0 for v in voltage])
        return [RotorSample(t, system_id, first, speeds, currents, volts, kind)]

    def decode_wire(self, frame: bytes, time_ns: int) -> list[Sample] | None:
        """Samples straight from a whole frame, without building its message object, for
        the high-rate messages of a replay: the rotors' ESC_TELEMETRY_1_TO_4 / 5_TO_8 (50 Hz
        and more), the positions (GLOBAL_POSITION_INT, LOCAL_POSITION_NED), and the
        fixed-layout types the monitor does not use (ATTITUDE...), which give no samples but
        whose frames are checked all the same. The same samples and counts as :meth:`decode`
        of the message :func:`~uav_energy.mavlink.fastpath.decode_frame` builds. None for
        any other frame, and for one the fast decoder does not take (damaged, signed,
        MAVLink 1): parse and :meth:`decode` it then, which counts its reject."""
        if len(frame) < 12:
            return None
        handler = self._wire.get(frame[7] | frame[8] << 8 | frame[9] << 16, _NOT_ON_THE_WIRE)
        if handler is _NOT_ON_THE_WIRE:
            return None  # a type decoded from its message (or not MAVLink 2)
        got = unpack_frame(frame if type(frame) is bytes else bytes(frame))
        if got is None:
            return None
        _msg_id, system_id, values = got
        return [] if handler is None else handler(values, system_id, time_ns)

    def _esc_wire(
        self, kind: str, first: int, rpm: slice, current: slice, voltage: slice
    ) -> Callable[[tuple[Any, ...], int, int], list[Sample]]:
        def samples(values: tuple[Any, ...], system_id: int, t: int) -> list[Sample]:
            self.decoded[kind] += 1
            return self._esc_group(
                t, system_id, first, kind, values[rpm], values[current], values[voltage]
            )

        return samples

    def _esc_status(self, m: Any, t: int) -> list[Sample]:
        speeds = tuple(self._speed("ESC_STATUS", float(r), True) for r in m.rpm)
        currents = tuple(_nan_if(c) for c in m.current)
        volts = tuple(_nan_if(v) for v in m.voltage)
        return [
            RotorSample(t, m.get_srcSystem(), int(m.index), speeds, currents, volts, "ESC_STATUS")
        ]

    def _rpm(self, m: Any, t: int) -> list[Sample]:
        speeds = tuple(
            NAN if (not math.isfinite(r) or r < 0) else self._speed("RPM", float(r), False)
            for r in (m.rpm1, m.rpm2)
        )
        return [RotorSample(t, m.get_srcSystem(), 0, speeds, source="RPM")]

    def _raw_rpm(self, m: Any, t: int) -> list[Sample]:
        r = float(m.frequency)
        speed = NAN if (not math.isfinite(r) or r < 0) else self._speed("RAW_RPM", r, False)
        return [RotorSample(t, m.get_srcSystem(), int(m.index), (speed,), source="RAW_RPM")]

    # --- battery ------------------------------------------------------------------------
    def _battery_status(self, m: Any, t: int) -> list[Sample]:
        return self._battery_status_of(
            t,
            m.get_srcSystem(),
            m.id,
            m.voltages,
            getattr(m, "voltages_ext", []) or [],
            m.current_battery,
            m.current_consumed,
            m.energy_consumed,
            m.battery_remaining,
            getattr(m, "charge_state", 0) or 0,
        )

    def _battery_status_wire(self, values: tuple[Any, ...], system_id: int, t: int) -> list[Sample]:
        self.decoded["BATTERY_STATUS"] += 1
        return self._battery_status_of(t, system_id, *_battery_values(values))

    def _battery_status_of(
        self,
        t: int,
        system_id: int,
        battery_id: int,
        voltages: Sequence[int],
        voltages_ext: Sequence[int],
        current_battery: int,
        current_consumed: int,
        energy_consumed: int,
        battery_remaining: int,
        charge_state: int = 0,
    ) -> list[Sample]:
        """BATTERY_STATUS's fields (mV cells, cA, mAh, hJ, %; -1 and UINT16_MAX unknown)."""
        cells = [c for c in voltages if c not in (UINT16_MAX,)]
        ext = [c for c in voltages_ext if c not in (0, UINT16_MAX)]
        # cells: per-cell mV, or the pack voltage in cell 0 (spec), UINT16_MAX = unused
        volts = (sum(cells) + sum(ext)) / 1000.0 if cells else NAN
        if not volts > 0:
            volts = NAN
        current = NAN if current_battery == -1 else current_battery / 100.0
        consumed = NAN if current_consumed == -1 else current_consumed * 3.6
        energy = NAN if energy_consumed == -1 else energy_consumed * 100.0
        remaining = NAN if battery_remaining == -1 else battery_remaining / 100.0
        return [
            BatterySample(
                t,
                system_id,
                int(battery_id),
                volts,
                current,
                consumed,
                energy,
                remaining,
                "BATTERY_STATUS",
                int(charge_state),
            )
        ]

    def _sys_status(self, m: Any, t: int) -> list[Sample]:
        return self._sys_status_of(
            t, m.get_srcSystem(), m.voltage_battery, m.current_battery, m.battery_remaining
        )

    def _sys_status_wire(self, values: tuple[Any, ...], system_id: int, t: int) -> list[Sample]:
        self.decoded["SYS_STATUS"] += 1
        return self._sys_status_of(t, system_id, *_sys_status_values(values))

    def _sys_status_of(
        self,
        t: int,
        system_id: int,
        voltage_battery: int,
        current_battery: int,
        battery_remaining: int,
    ) -> list[Sample]:
        """SYS_STATUS's battery fields (mV, cA, %; UINT16_MAX, 0 and -1 unknown)."""
        volts = NAN if voltage_battery in (UINT16_MAX, 0) else voltage_battery / 1000.0
        current = NAN if current_battery == -1 else current_battery / 100.0
        remaining = NAN if battery_remaining == -1 else battery_remaining / 100.0
        return [BatterySample(t, system_id, -1, volts, current, NAN, NAN, remaining, "SYS_STATUS")]

    # --- position, home, wind -----------------------------------------------------------
    def _global_position(self, m: Any, t: int) -> list[Sample]:
        return self._global_position_of(
            t, m.get_srcSystem(), m.lat, m.lon, m.relative_alt, m.vx, m.vy, m.vz
        )

    def _global_position_wire(
        self, values: tuple[Any, ...], system_id: int, t: int
    ) -> list[Sample]:
        self.decoded["GLOBAL_POSITION_INT"] += 1
        return self._global_position_of(t, system_id, *_global_position_values(values))

    def _global_position_of(
        self,
        t: int,
        system_id: int,
        lat: int,
        lon: int,
        relative_alt: int,
        vx: int,
        vy: int,
        vz: int,
    ) -> list[Sample]:
        """GLOBAL_POSITION_INT's fields (degE7, mm, cm/s NED) as a sample; lat = lon = 0 is
        no fix."""
        if lat == 0 and lon == 0:
            return []  # no fix
        vel = (vy / 100.0, vx / 100.0, -vz / 100.0)
        return [
            PositionSample(
                t,
                system_id,
                None,
                vel,
                lat / 1e7,
                lon / 1e7,
                relative_alt / 1000.0,
                "GLOBAL_POSITION_INT",
            )
        ]

    def _local_position(self, m: Any, t: int) -> list[Sample]:
        return self._local_position_of(t, m.get_srcSystem(), m.x, m.y, m.z, m.vx, m.vy, m.vz)

    def _local_position_wire(self, values: tuple[Any, ...], system_id: int, t: int) -> list[Sample]:
        self.decoded["LOCAL_POSITION_NED"] += 1
        return self._local_position_of(t, system_id, *_local_position_values(values))

    def _local_position_of(
        self, t: int, system_id: int, x: float, y: float, z: float, vx: float, vy: float, vz: float
    ) -> list[Sample]:
        """LOCAL_POSITION_NED's fields (m, m/s NED) as an ENU sample; a position that is not
        finite is rejected."""
        pos = (float(y), float(x), -float(z))
        vel = (float(vy), float(vx), -float(vz))
        if not all(math.isfinite(v) for v in pos):
            self.rejects["LOCAL_POSITION_NED: non-finite position"] += 1
            return []
        return [PositionSample(t, system_id, pos, vel, source="LOCAL_POSITION_NED")]

    def _home(self, m: Any, t: int) -> list[Sample]:
        return [
            HomeSample(
                t, m.get_srcSystem(), m.latitude / 1e7, m.longitude / 1e7, m.altitude / 1000.0
            )
        ]

    def _wind(self, m: Any, t: int) -> list[Sample]:
        speed = float(m.speed)
        if not math.isfinite(speed) or speed < 0:
            self.rejects["WIND: invalid speed"] += 1
            return []
        toward = math.radians(float(m.direction) + 180.0)
        vz = float(m.speed_z) if math.isfinite(m.speed_z) else 0.0
        return [
            WindSample(
                t, m.get_srcSystem(), (speed * math.sin(toward), speed * math.cos(toward), vz)
            )
        ]

    def _wind_cov(self, m: Any, t: int) -> list[Sample]:
        n, e, d = float(m.wind_x), float(m.wind_y), float(m.wind_z)
        if not (math.isfinite(n) and math.isfinite(e)):
            return []
        return [WindSample(t, m.get_srcSystem(), (e, n, -d if math.isfinite(d) else 0.0))]

    # --- mission, heartbeat, time --------------------------------------------------------
    def _mission_item(self, m: Any, t: int) -> list[Sample]:
        if getattr(m, "mission_type", 0) != 0:
            return []  # a geofence or rally point, not a waypoint to fly
        return [MissionItemSample(t, m.get_srcSystem(), message_to_item(m))]

    def _mission_current(self, m: Any, t: int) -> list[Sample]:
        total = getattr(m, "total", None)
        return [
            MissionProgressSample(
                t,
                m.get_srcSystem(),
                current_seq=int(m.seq),
                total=None if total in (None, UINT16_MAX) else int(total),
            )
        ]

    def _mission_count(self, m: Any, t: int) -> list[Sample]:
        if getattr(m, "mission_type", 0) != 0:
            return []
        return [MissionProgressSample(t, m.get_srcSystem(), total=int(m.count))]

    def _mission_reached(self, m: Any, t: int) -> list[Sample]:
        return [MissionProgressSample(t, m.get_srcSystem(), reached_seq=int(m.seq))]

    def _heartbeat(self, m: Any, t: int) -> list[Sample]:
        return [
            HeartbeatSample(
                t,
                m.get_srcSystem(),
                m.get_srcComponent(),
                int(m.type),
                int(m.autopilot),
                int(m.system_status),
                int(m.base_mode),
            )
        ]

    def _param_value(self, m: Any, t: int) -> list[Sample]:
        name = m.param_id
        if isinstance(name, bytes):
            name = name.decode("ascii", "replace")
        name = str(name).rstrip("\x00")
        value = float(m.param_value)
        if not name or not math.isfinite(value):
            raise ValueError("a parameter without a name or a value")
        return [ParamSample(t, m.get_srcSystem(), name, value)]

    def _servo_output(self, m: Any, t: int) -> list[Sample]:
        n = 16 if getattr(m, "servo16_raw", None) is not None else 8
        pwm = tuple(
            float(v) if (v := getattr(m, f"servo{k}_raw", 0) or 0) > 0 else NAN
            for k in range(1, n + 1)
        )
        return [MotorCommandSample(t, m.get_srcSystem(), int(m.port), pwm)]

    def _highres_imu(self, m: Any, t: int) -> list[Sample]:
        f = (float(m.xacc), float(m.yacc), float(m.zacc))
        if not all(math.isfinite(x) for x in f):
            raise ValueError("an acceleration that is not a number")
        return [ImuSample(t, m.get_srcSystem(), f)]

    def _scaled_imu(self, m: Any, t: int) -> list[Sample]:
        g = MILLI_G_M_S2
        return [ImuSample(t, m.get_srcSystem(), (m.xacc * g, m.yacc * g, m.zacc * g))]

    def _system_time(self, m: Any, t: int) -> list[Sample]:
        return [TimeSample(t, m.get_srcSystem(), int(m.time_unix_usec), int(m.time_boot_ms))]
