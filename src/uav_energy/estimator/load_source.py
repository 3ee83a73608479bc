"""Where the monitor's load comes from: a ladder of rotor-speed sources, best first.

1. ``esc rpm``: the ESCs' own speed telemetry (ESC_STATUS, ESC_TELEMETRY, RPM).
2. ``motor commands``: the motor outputs (SERVO_OUTPUT_RAW) and the measured battery
   voltage through the DC motor's steady state (:mod:`.command_speeds`).
3. ``thrust``: no motor outputs either; the total thrust from the accelerometer (T = m
   |a - g| along the body axis, while the vehicle is armed) and the profile's lift
   coefficient give the rotors' common speed (:func:`uav_energy.model.hover.rotor_speed_for_thrust_rad_s`).
4. ``current only``: no rotor speed at all; the packs are driven by the measured battery
   current (what a flight stack does), and the mission is priced by the currents learnt
   per flight phase (:mod:`.phase_currents`; the model's, scaled to the measured load, for
   a phase not yet flown).

Every prediction records its rung (``Prediction.load_source``); ``none`` says there is
neither a rotor speed nor a measured current, and what to give.
"""

from __future__ import annotations

ESC_RPM = "esc rpm"
COMMANDS = "motor commands"
THRUST = "thrust"
CURRENT_ONLY = "current only"
NONE = "none"

RUNGS = (ESC_RPM, COMMANDS, THRUST, CURRENT_ONLY)
"""Best first."""

ARMED_STATES = (4, 5, 6)
"""MAV_STATE_ACTIVE, CRITICAL, EMERGENCY: the vehicle is armed (its motors may lift)."""
CHOICES = ("auto", "commands", "thrust", "current")
"""What a user may ask for: the best rung the data has, or at most commands / thrust /
current only (to compare the rungs on one log, and against what a flight stack does)."""

WHY = {
    ESC_RPM: "rotor speeds from the ESC telemetry",
    COMMANDS: "rotor speeds from the motor commands and the battery voltage (no ESC rpm)",
    THRUST: "rotor speeds from the thrust the accelerometer measures (no ESC rpm, no motor "
    "outputs)",
    CURRENT_ONLY: "the measured battery current drives the packs",
    NONE: "no rotor speeds and no measured battery current: log ESC rpm (ESC_STATUS, "
    "ESC telemetry), motor outputs (SERVO_OUTPUT_RAW, RCOU, actuator_outputs) or the "
    "battery current",
}


def allowed(choice: str, rung: str) -> bool:
    """Whether ``rung`` may be used when the user asked for ``choice``."""
    if choice == "current":
        return rung == CURRENT_ONLY
    if choice == "thrust":
        return rung in (THRUST, CURRENT_ONLY)
    if choice == "commands":
        return rung in (COMMANDS, THRUST, CURRENT_ONLY)
    return True


def better(a: str, b: str) -> bool:
    """Whether rung ``a`` is better than ``b`` (``none`` is worst)."""
    order = {r: k for k, r in enumerate(RUNGS)}
    return order.get(a, len(RUNGS)) < order.get(b, len(RUNGS))
