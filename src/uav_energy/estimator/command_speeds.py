"""Rotor speed from the motor commands: the second rung of :mod:`.load_source`.

A vehicle that logs no ESC rpm still logs what it told its motors: SERVO_OUTPUT_RAW (from
ArduPilot's RCOU, PX4's actuator_outputs, a Betaflight log's motor outputs), in
microseconds. The vehicle's parameters say which outputs drive motors and over what range:

- which: ArduPilot's ``SERVOn_FUNCTION`` 33..40 (motor 1..8); without them, outputs 1-4;
- the range: ArduPilot's ``MOT_PWM_MIN/MAX`` (``RC3_MIN/MAX`` when those are 0), PX4's
  ``PWM_MAIN_MIN/MAX`` or ``PWM_MIN/MAX``; without them 1000-2000 us.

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


class CommandSpeeds:
    """Turns one port's outputs into the four rotors' speeds (see the module)."""

    def __init__(self, motor: MotorParams) -> None:
        self.motor = motor
        self.params: dict[str, float] = {}
        self._plan: tuple[tuple[int, ...], float, float] | None = None

    def observe_param(self, name: str, value: float) -> None:
        if name.startswith(("SERVO", "MOT_PWM", "RC3_", "PWM_")):
            self.params[name] = value
            self._plan = None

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
        outputs = self.motor_outputs()
        lo, hi, source = self.pwm_range_us()
        return (
            f"motors on outputs {', '.join(map(str, outputs))}, {lo:.0f}-{hi:.0f} us ({source}); "
            "speed at duty x battery voltage through the profile's motor"
        )

    def speeds(self, s: MotorCommandSample, supply_v: float) -> tuple[float, ...] | None:
        """The four rotors' speeds (rad/s), or None when this port holds none of the
        motors (or not all of them)."""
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
            duty = min(max((pwm - lo) / (hi - lo), 0.0), 1.0)
            out.append(steady_speed_rad_s(self.motor, duty * supply_v) if duty > 0 else 0.0)
        return tuple(out)
