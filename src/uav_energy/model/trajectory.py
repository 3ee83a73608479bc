"""The six-stage control law in time: rotor speeds, position and attitude at time t of a leg.

:func:`motion.plan_leg` gives the switching times; this module turns one planned leg into
piecewise-constant rotor commands (eqs. sub1-sub6) and the kinematics the decoupled model
implies:

- stages 1, 3, 5 change attitude in place: the position holds (the paper's model ignores
  the drift and the sink during attitude changes), pitch then roll follow a bang-bang
  profile (constant angular acceleration for half of each change, then deceleration);
- stage 2 accelerates uniformly along w_hat at A2/m from rest, stage 4 brakes at A4/m to
  rest; velocity is the derivative of that position (so it is 0 during stage 3);
- after tau_14 the UAV hovers at w_D with all rotors at v_h.

Rotor numbering follows the paper (v1..v4). A rotor at 0 is stopped.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from uav_energy.model.motion import LegPlan

INV_SQRT2 = 1.0 / math.sqrt(2.0)


def attitude_rotor_pattern(sub: int, v: float) -> tuple[float, float, float, float]:
    """Rotor speeds (v1, v2, v3, v4) of attitude sub-interval ``sub`` in 0..3 (eqs. sub1-sub4)."""
    h = v * INV_SQRT2
    if sub == 0:
        return (h, 0.0, h, v)
    if sub == 1:
        return (h, v, h, 0.0)
    if sub == 2:
        return (0.0, h, v, h)
    if sub == 3:
        return (v, h, 0.0, h)
    raise ValueError(f"attitude sub-interval must be 0..3, got {sub}")


@dataclass(frozen=True)
class LegState:
    """The commanded state of a leg at one instant (ENU metres, m/s, rad, rad/s)."""

    stage: int
    """1..5 during the leg, 6 once hovering at the destination."""
    position_m: tuple[float, float, float]
    velocity_m_s: tuple[float, float, float]
    pitch_rad: float
    roll_rad: float
    rotor_speeds_rad_s: tuple[float, float, float, float]


def _bang_bang(fraction: float) -> float:
    """Share of an angle change done after ``fraction`` of its time (accelerate, then brake)."""
    f = min(max(fraction, 0.0), 1.0)
    return 2.0 * f * f if f <= 0.5 else 1.0 - 2.0 * (1.0 - f) ** 2


class LegTimeline:
    """A planned (scalar) leg, ready to be sampled in time. Build once per leg."""

    def __init__(self, plan: LegPlan, hover_speed_rad_s: float) -> None:
        if np.ndim(plan.travel_time_s) != 0:
            raise ValueError("LegTimeline needs a single leg (scalar LegPlan)")
        self.plan = plan
        self.hover_speed_rad_s = float(hover_speed_rad_s)
        self.v = float(plan.rotor_speed_rad_s)
        self.intervals = [float(x) for x in plan.interval_durations_s]
        self.switch_times = [0.0, *np.cumsum(self.intervals).tolist()]
        self.duration_s = self.switch_times[-1]
        self.start = np.asarray(plan.start_m, dtype=float)
        self.end = np.asarray(plan.end_m, dtype=float)
        self.w_hat = np.asarray(plan.direction, dtype=float)
        t2 = float(plan.stage_durations_s[1])
        t4 = float(plan.stage_durations_s[3])
        self.d2 = float(plan.accel_distance_m)
        self.v_peak = float(plan.peak_speed_m_s)
        self.a2 = self.v_peak / t2 if t2 > 0 else 0.0
        self.a4 = self.v_peak / t4 if t4 > 0 else 0.0
        # attitude waypoints: hover -> accelerating -> braking -> hover
        self._att = [
            (float(plan.hover_start.pitch_rad), float(plan.hover_start.roll_rad)),
            (float(plan.accelerating.pitch_rad), float(plan.accelerating.roll_rad)),
            (float(plan.braking.pitch_rad), float(plan.braking.roll_rad)),
            (float(plan.hover_end.pitch_rad), float(plan.hover_end.roll_rad)),
        ]

    def interval_index(self, t: float) -> int:
        """Index 0..13 of the switching interval (tau_j, tau_j+1] containing t; 14 past tau_14.

        Intervals are half-open as in the paper; t = 0 belongs to the first. Sample at the
        midpoint of a step to get the command that holds over the step.
        """
        if t > self.duration_s:
            return 14
        if t <= 0.0:
            return 0
        return bisect.bisect_left(self.switch_times, t) - 1

    def next_switch_after(self, t: float) -> float:
        """The first switching time strictly after t (inf once hovering)."""
        k = bisect.bisect_right(self.switch_times, t)
        return self.switch_times[k] if k < len(self.switch_times) else math.inf

    def rotor_command(self, t: float) -> tuple[float, float, float, float]:
        """Rotor speeds commanded by eqs. sub1-sub6 at time t of the leg."""
        j = self.interval_index(t)
        if j >= 14:
            h = self.hover_speed_rad_s
            return (h, h, h, h)
        if j in (4, 9):
            v = self.v
            return (v, v, v, v)
        sub = j if j < 4 else (j - 5 if j < 9 else j - 10)
        return attitude_rotor_pattern(sub, self.v)

    def _attitude(self, stage_start: int, t: float) -> tuple[float, float]:
        """Pitch/roll while changing attitude from waypoint k to k+1 (k = 0, 1, 2)."""
        k = {0: 0, 5: 1, 10: 2}[stage_start]
        (p0, r0), (p1, r1) = self._att[k], self._att[k + 1]
        t0 = self.switch_times[stage_start]
        tp = self.intervals[stage_start] + self.intervals[stage_start + 1]
        tr = self.intervals[stage_start + 2] + self.intervals[stage_start + 3]
        dp = math.remainder(p1 - p0, 2.0 * math.pi)
        dr = r1 - r0
        s = t - t0
        pitch = p0 + dp * (_bang_bang(s / tp) if tp > 0 else 1.0)
        roll = r0 + dr * (_bang_bang((s - tp) / tr) if tr > 0 else (1.0 if s >= tp else 0.0))
        return pitch, roll

    def state(self, t: float) -> LegState:
        """Commanded state at time t in [0, inf) from the start of the leg."""
        cmd = self.rotor_command(t)
        st = self.switch_times
        w = self.w_hat
        zero = (0.0, 0.0, 0.0)
        if t >= self.duration_s:
            p, r = self._att[3]
            return LegState(6, tuple(self.end.tolist()), zero, p, r, cmd)
        if t <= st[4]:
            p, r = self._attitude(0, t)
            return LegState(1, tuple(self.start.tolist()), zero, p, r, cmd)
        if t <= st[5]:
            s = t - st[4]
            pos = self.start + w * (0.5 * self.a2 * s * s)
            vel = w * (self.a2 * s)
            p, r = self._att[1]
            return LegState(2, tuple(pos.tolist()), tuple(vel.tolist()), p, r, cmd)
        if t <= st[9]:
            p, r = self._attitude(5, t)
            pos = self.start + w * self.d2
            return LegState(3, tuple(pos.tolist()), zero, p, r, cmd)
        if t <= st[10]:
            s = t - st[9]
            along = self.d2 + self.v_peak * s - 0.5 * self.a4 * s * s
            pos = self.start + w * along
            vel = w * (self.v_peak - self.a4 * s)
            p, r = self._att[2]
            return LegState(4, tuple(pos.tolist()), tuple(vel.tolist()), p, r, cmd)
        p, r = self._attitude(10, t)
        return LegState(5, tuple(self.end.tolist()), zero, p, r, cmd)
