"""The end of a flight on an empty pack: the rotors coast down and the vehicle comes down.

Once the available well y1 of the last usable pack is empty (the KiBaM's end of flight) no
current can be drawn: nothing drives the motors. A rotor that is not driven slows under the
torques the motor model says a spinning rotor must be given (eq. current with i_r = 0):

    J dv/dt = -(T_f + D_f v + kappa_0 v^2)                                       (coast)

until it stops, where the Coulomb friction T_f holds it; solved in closed form
(:func:`coast_down_speed_rad_s`). Its speed and deceleration put exactly 0 A into eq.
current: a monitor that reads them sees a rotor that draws nothing. (The simulator's motor
lag is an ESC following its command; with no power there is no command to follow.)

The thrust rho sum v_i^2 of the four rotors falls with them, and so does the vehicle:

    m dw/dt = rho sum_i v_i(t)^2 - m g - 0.5 rho_air C_d A |w| w                 (fall)

with w the vertical speed (up positive), the thrust taken as vertical and the airframe's
drag area as in the wind force (:mod:`uav_energy.model.hover`), from the height and vertical
speed the vehicle had when the pack emptied, down to the ground z = 0, where it stops (no
bounce). The horizontal motion is not modelled: the vehicle comes down where its pack
emptied (the monitor predicts energy, not where a vehicle falls). (fall) is integrated once,
when the descent starts, by classical Runge-Kutta on a fixed grid (1 ms while a rotor turns,
10 ms after), the rotor speeds in it from the closed form: the descent is the same however a
caller steps through it.

With Table I (m = 1.3 kg, C_d A = 0.1 m^2) the rotors stop 0.35 s after the pack empties
in a hover, and the fall tends to sqrt(m g / (0.5 rho_air C_d A)) = 14.4 m/s: from 40 m the
vehicle hits the ground at 14.3 m/s, 3.9 s after the pack emptied (a crash: this is what an
empty pack does to a quadrotor). It disarms once it is on the ground and its rotors have
stopped (:attr:`UnpoweredDescent.disarm_time_s`).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass

from uav_energy.model.hover import AIR_DENSITY_KG_M3
from uav_energy.model.params import STANDARD_GRAVITY_M_S2, AirframeParams, MotorParams

TURNING_STEP_S = 1e-3
"""The Runge-Kutta step of (fall) while a rotor still turns (the thrust changes quickly)."""
FALLING_STEP_S = 1e-2
"""The step once every rotor has stopped (gravity and drag alone: smooth)."""


def _coast_terms(motor: MotorParams) -> tuple[float, float, float, float]:
    return (
        motor.friction_torque_n_m,
        motor.viscous_damping_n_m_s_rad,
        motor.drag_coefficient_n_m_s2_rad2,
        motor.rotor_inertia_kg_m2,
    )


def coast_down_accel_rad_s2(motor: MotorParams, speed_rad_s: float) -> float:
    """dv/dt of an undriven rotor, (coast): -(T_f + D_f v + kappa_0 v^2) / J; 0 at rest
    (and for a massless rotor, J = 0, which stops at once)."""
    a, b, c, inertia = _coast_terms(motor)
    if not speed_rad_s > 0.0 or inertia == 0.0:
        return 0.0
    v = speed_rad_s
    return -(a + b * v + c * v * v) / inertia


def coast_down_time_s(motor: MotorParams, speed_rad_s: float) -> float:
    """How long an undriven rotor at ``speed_rad_s`` takes to stop: J int_0^v0 dv / (T_f +
    D_f v + kappa_0 v^2), in closed form (the quadratic's three cases)."""
    a, b, c, inertia = _coast_terms(motor)
    v0 = speed_rad_s
    if not v0 > 0.0 or inertia == 0.0:
        return 0.0
    if c == 0.0:
        if b == 0.0:
            return inertia * v0 / a
        return inertia / b * math.log1p(b * v0 / a)
    disc = b * b - 4.0 * a * c
    if abs(disc) <= 1e-9 * b * b:  # a double root at -b / 2c
        r = b / (2.0 * c)
        return inertia / c * (1.0 / r - 1.0 / (v0 + r))
    if disc < 0.0:
        s = math.sqrt(-disc)
        return 2.0 * inertia / s * (math.atan((2.0 * c * v0 + b) / s) - math.atan(b / s))
    s = math.sqrt(disc)
    b_minus_s = 4.0 * a * c / (b + s)  # b - s without the cancellation
    x0 = (2.0 * c * v0 + b_minus_s) / (2.0 * c * v0 + b + s)
    return inertia / s * math.log(x0 * (b + s) / b_minus_s)


def coast_down_speed_rad_s(motor: MotorParams, speed_rad_s: float, t_s: float) -> float:
    """The speed of an undriven rotor ``t_s`` after it was at ``speed_rad_s``, (coast) in
    closed form; 0 from :func:`coast_down_time_s` on."""
    v0 = speed_rad_s
    if not v0 > 0.0:
        return 0.0
    if t_s <= 0.0:
        return v0
    if t_s >= coast_down_time_s(motor, v0):
        return 0.0
    a, b, c, inertia = _coast_terms(motor)
    if c == 0.0:
        if b == 0.0:
            return v0 - a * t_s / inertia
        return max((v0 + a / b) * math.exp(-b * t_s / inertia) - a / b, 0.0)
    disc = b * b - 4.0 * a * c
    if abs(disc) <= 1e-9 * b * b:
        r = b / (2.0 * c)
        return max(1.0 / (1.0 / (v0 + r) + c * t_s / inertia) - r, 0.0)
    if disc < 0.0:
        s = math.sqrt(-disc)
        theta = math.atan((2.0 * c * v0 + b) / s) - s * t_s / (2.0 * inertia)
        return max((s * math.tan(theta) - b) / (2.0 * c), 0.0)
    s = math.sqrt(disc)
    b_minus_s = 4.0 * a * c / (b + s)
    y = (2.0 * c * v0 + b_minus_s) / (2.0 * c * v0 + b + s) * math.exp(-s * t_s / inertia)
    return max((y * (b + s) - b_minus_s) / (2.0 * c * (1.0 - y)), 0.0)


@dataclass(frozen=True)
class DescentState:
    """The vehicle ``time_s`` after its descent began."""

    time_s: float
    height_m: float
    vertical_speed_m_s: float
    """Up positive: negative while it comes down, 0 on the ground."""
    rotor_speeds_rad_s: tuple[float, ...]
    rotor_accels_rad_s2: tuple[float, ...]
    on_ground: bool


class UnpoweredDescent:
    """(coast) and (fall) from the moment the pack emptied: :meth:`state` at any time since.

    ``height_m`` is above the ground (z = 0); a vehicle at or below it is on the ground.
    """

    def __init__(
        self,
        airframe: AirframeParams,
        motor: MotorParams,
        height_m: float,
        vertical_speed_m_s: float,
        rotor_speeds_rad_s: Sequence[float],
    ) -> None:
        self.airframe = airframe
        self.motor = motor
        self.initial_speeds_rad_s = tuple(max(float(v), 0.0) for v in rotor_speeds_rad_s)
        self.stop_time_s = max(
            (coast_down_time_s(motor, v) for v in self.initial_speeds_rad_s), default=0.0
        )
        self._drag_per_kg = 0.5 * AIR_DENSITY_KG_M3 * airframe.drag_area_m2 / airframe.mass_kg
        self._times = [0.0]
        self._states = [(float(height_m), float(vertical_speed_m_s))]
        if height_m <= 0.0:
            self.landing_time_s = 0.0
            self.impact_speed_m_s = 0.0
        else:
            self._integrate()
        self.disarm_time_s = max(self.landing_time_s, self.stop_time_s)
        """On the ground with every rotor stopped: the autopilot disarms."""

    # --- (fall) -------------------------------------------------------------------------
    def _thrust_per_kg(self, t: float) -> float:
        if t >= self.stop_time_s:
            return 0.0
        speeds = (coast_down_speed_rad_s(self.motor, v, t) for v in self.initial_speeds_rad_s)
        thrust = self.airframe.lift_coefficient_n_s2_rad2 * sum(v * v for v in speeds)
        return thrust / self.airframe.mass_kg

    def _accel(self, t: float, w: float) -> float:
        return self._thrust_per_kg(t) - STANDARD_GRAVITY_M_S2 - self._drag_per_kg * abs(w) * w

    def _rk4(self, t: float, z: float, w: float, h: float) -> tuple[float, float]:
        k1z, k1w = w, self._accel(t, w)
        k2z, k2w = w + 0.5 * h * k1w, self._accel(t + 0.5 * h, w + 0.5 * h * k1w)
        k3z, k3w = w + 0.5 * h * k2w, self._accel(t + 0.5 * h, w + 0.5 * h * k2w)
        k4z, k4w = w + h * k3w, self._accel(t + h, w + h * k3w)
        return (
            z + h / 6.0 * (k1z + 2.0 * k2z + 2.0 * k3z + k4z),
            w + h / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w),
        )

    def _integrate(self) -> None:
        t, (z, w) = self._times[0], self._states[0]
        while True:
            if t < self.stop_time_s:
                h = min(TURNING_STEP_S, self.stop_time_s - t)  # a grid point where they stop
            else:
                h = FALLING_STEP_S
            z1, w1 = self._rk4(t, z, w, h)
            if z1 <= 0.0:
                lo, hi = 0.0, h  # the ground inside this step: where the partial step reaches 0
                for _ in range(60):
                    mid = 0.5 * (lo + hi)
                    lo, hi = (mid, hi) if self._rk4(t, z, w, mid)[0] > 0.0 else (lo, mid)
                _, w_hit = self._rk4(t, z, w, hi)
                self.landing_time_s = t + hi
                self.impact_speed_m_s = abs(w_hit)
                return
            t, z, w = t + h, z1, w1
            self._times.append(t)
            self._states.append((z, w))

    # --- reading ------------------------------------------------------------------------
    def state(self, t_s: float) -> DescentState:
        """The vehicle ``t_s`` seconds after the descent began (t_s >= 0)."""
        t = max(t_s, 0.0)
        speeds = tuple(coast_down_speed_rad_s(self.motor, v, t) for v in self.initial_speeds_rad_s)
        accels = tuple(coast_down_accel_rad_s2(self.motor, v) for v in speeds)
        if t >= self.landing_time_s:
            return DescentState(t, 0.0, 0.0, speeds, accels, True)
        i = bisect.bisect_right(self._times, t) - 1
        z, w = self._rk4(self._times[i], *self._states[i], t - self._times[i])
        return DescentState(t, max(z, 0.0), w, speeds, accels, False)
