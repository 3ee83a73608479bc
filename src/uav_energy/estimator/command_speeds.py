"""Rotor speed from the motor commands: the second rung of :mod:`.load_source`.

A vehicle that logs no ESC rpm still logs what it told its motors: SERVO_OUTPUT_RAW (from
ArduPilot's RCOU, PX4's actuator_outputs, a Betaflight log's motor outputs), in
microseconds. The vehicle's parameters say which outputs drive motors and over what range:

- which: ArduPilot's ``SERVOn_FUNCTION`` 33..40 (motor 1..8); without them, outputs 1-4;
- the range: ArduPilot's ``MOT_PWM_MIN/MAX`` (``RC3_MIN/MAX`` when those are 0), PX4's
  ``PWM_MAIN_MIN/MAX`` or ``PWM_MIN/MAX``; without them 1000-2000 us.

PX4 with UAVCAN ESCs (``UAVCAN_ENABLE`` >= 3: sensors and ESCs on the bus) drives its motors
with the UAVCAN ESC raw command, 0..8191 (a duty of raw/8191), not a PWM pulse, and streams
it on the UAVCAN driver's own actuator_outputs instance (its SERVO_OUTPUT_RAW port; which
instance that is depends on the order the drivers started). That port is known by its
values: a raw command above idle exceeds any PWM pulse (> 2500 "us"). From then on its
outputs 1-4 are the motors, at duty raw/8191; until then, and on the other ports (the PWM
outputs, which do not drive the motors), no speeds.

An ESC applies about the duty d = (pwm - min) / (max - min) of its supply V to the motor;
the rotor's steady speed at e = d V is :func:`uav_energy.model.motor.steady_speed_rad_s`
with the profile's motor (not the learnt one: the speeds would then chase the fit that is
made on them). The current model learns the rest against the measured current.
"""

from __future__ import annotations

import math

from uav_energy.model.motor import steady_speed_rad_s
from uav_energy.model.params import MotorParams
from uav_energy.samples import MotorCommandSample

ROTORS = 4
MOTOR_FUNCTION_FIRST = 33
"""ArduPilot SERVOn_FUNCTION: 33 = Motor1 ... 40 = Motor8."""
RANGE_PARAMS = (
    ("MOT_PWM_MIN", "MOT_PWM_MAX"),
    ("RC3_MIN", "RC3_MAX"),
    ("PWM_MAIN_MIN", "PWM_MAIN_MAX"),
    ("PWM_MIN", "PWM_MAX"),
)
"""Where the motors' PWM range is, first found first (ArduPilot falls back from MOT_PWM_*
= 0 to the throttle channel's RC3_*)."""
DEFAULT_RANGE_US = (1000.0, 2000.0)
OUTPUTS_PER_PORT = 8
UAVCAN_ESC_ENABLE = 3
"""PX4 UAVCAN_ENABLE: 3 = sensors and actuators (ESCs) on the bus."""
UAVCAN_RAW_MAX = 8191.0
"""PX4's UAVCAN ESC raw command: 0..8191 (uavcan.equipment.esc.RawCommand, 14 bits)."""
PWM_CEILING_US = 2500.0
"""No PWM pulse is this long (PX4 limits PWM_MAX to 2150 us): an output above it is a raw
command."""


class CommandSpeeds:
    """Turns one port's outputs into the four rotors' speeds (see the module)."""

    def __init__(self, motor: MotorParams) -> None:
        self.motor = motor
        self.params: dict[str, float] = {}
        self._plan: tuple[tuple[int, ...], float, float] | None = None
        self.uavcan_port: int | None = None
        """The SERVO_OUTPUT_RAW port carrying the UAVCAN ESC raw command, once seen."""

    def observe_param(self, name: str, value: float) -> None:
        if name.startswith(("SERVO", "MOT_PWM", "RC3_", "PWM_", "UAVCAN_ENABLE")):
            self.params[name] = value
            self._plan = None

    @property
    def uavcan_escs(self) -> bool:
        """PX4 drives its motors over UAVCAN (``UAVCAN_ENABLE`` >= 3)."""
        return self.params.get("UAVCAN_ENABLE", 0.0) >= UAVCAN_ESC_ENABLE

    def motor_outputs(self) -> tuple[int, ...]:
        """The output numbers (1-based) of motors 1..4."""
        by_motor: dict[int, int] = {}
        for name, value in self.params.items():
            if name.startswith("SERVO") and name.endswith("_FUNCTION"):
                number = name[5:-9]
                motor = int(value) - MOTOR_FUNCTION_FIRST
                if number.isdigit() and 0 <= motor < ROTORS:
                    by_motor.setdefault(motor, int(number))
        if len(by_motor) == ROTORS:
            return tuple(by_motor[m] for m in range(ROTORS))
        return tuple(range(1, ROTORS + 1))

    def pwm_range_us(self) -> tuple[float, float, str]:
        """(min, max, where from) of the motors' outputs."""
        for lo_name, hi_name in RANGE_PARAMS:
            lo, hi = self.params.get(lo_name), self.params.get(hi_name)
            if lo is not None and hi is not None and 0 < lo < hi:
                return lo, hi, f"{lo_name}/{hi_name}"
        return (*DEFAULT_RANGE_US, "default 1000-2000 us")

    def describe(self) -> str:
        if self.uavcan_escs:
            where = (
                f"port {self.uavcan_port}"
                if self.uavcan_port is not None
                else f"the port whose outputs exceed {PWM_CEILING_US:.0f} (none seen yet)"
            )
            return (
                f"UAVCAN ESCs (UAVCAN_ENABLE = {self.params['UAVCAN_ENABLE']:g}): motors on "
                f"outputs 1-4 of {where}, raw command 0-{UAVCAN_RAW_MAX:.0f}; speed at duty "
                "raw/8191 x battery voltage through the profile's motor"
            )
        outputs = self.motor_outputs()
        lo, hi, source = self.pwm_range_us()
        return (
            f"motors on outputs {', '.join(map(str, outputs))}, {lo:.0f}-{hi:.0f} us ({source}); "
            "speed at duty x battery voltage through the profile's motor"
        )

    def speeds(self, s: MotorCommandSample, supply_v: float) -> tuple[float, ...] | None:
        """The four rotors' speeds (rad/s), or None when this port holds none of the
        motors (or not all of them)."""
        if self.uavcan_escs:
            return self._uavcan_speeds(s, supply_v)
        plan = self._plan
        if plan is None:
            lo, hi, _ = self.pwm_range_us()
            plan = self._plan = (self.motor_outputs(), lo, hi)
        outputs, lo, hi = plan
        first = s.port * OUTPUTS_PER_PORT + 1
        out = []
        for number in outputs:
            k = number - first
            if not 0 <= k < len(s.pwm_us):
                return None
            pwm = s.pwm_us[k]
            if not math.isfinite(pwm):
                return None
            out.append(self._speed((pwm - lo) / (hi - lo), supply_v))
        return tuple(out)

    def _uavcan_speeds(self, s: MotorCommandSample, supply_v: float) -> tuple[float, ...] | None:
        if self.uavcan_port is None and any(
            math.isfinite(x) and x > PWM_CEILING_US for x in s.pwm_us
        ):
            self.uavcan_port = s.port
        if s.port != self.uavcan_port:
            return None
        raw = s.pwm_us[:ROTORS]
        if len(raw) < ROTORS:
            return None
        # 0 on the wire (NaN here) is the ESC's stop command: the bus carries no arming
        # pulse, so an unused-looking output is a stopped motor
        return tuple(
            self._speed(x / UAVCAN_RAW_MAX if math.isfinite(x) else 0.0, supply_v) for x in raw
        )

    def _speed(self, duty: float, supply_v: float) -> float:
        duty = min(max(duty, 0.0), 1.0)
        return steady_speed_rad_s(self.motor, duty * supply_v) if duty > 0 else 0.0
