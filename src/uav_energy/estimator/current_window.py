"""The measured battery current and the rotors' regressors averaged over a window (issue 18).

A real log's rotor speeds jitter from sample to sample (ESC rpm quantised and noisy, or
motor commands turned into speeds). Compared instant by instant, and left out whenever the
speeds' sum moved by 3% or the inertial current of the jitter (``J dv/dt / kappa_T``, dv/dt
a low-pass of the jittering speeds) passed 1% of the current, every one of the Betaflight
log's 247 reports was a transient. Over a window the jitter averages out: the current
filter compares **means over a window**.

A window is two *segments*, each from one battery report to the first at least
``WINDOW_S / 2`` later (the two halves tell a real transient from jitter). Over a segment:

- the measured current's mean: the trapezoid of its reports in time (a report is a sample
  of the current at its instant);
- the model's: the same trapezoid of the rotors' regressors at the same instants (what eq.
  current is linear in: per turning rotor ``(1, v, v^2, dv/dt)``, summed over the rotors;
  the avionics' 1), the rotors interpolated to each report's instant (a report between two
  rotor samples waits for the second). Sampled the way the current is: the time mean of
  the rotors between 2 Hz reports is not what the reports' trapezoid measures where the
  load steps between them (the simulator's stages: 1 A of bias at 100 A), nor on the PX4
  log's rotors at ~3 Hz. With the power balance (not linear in the ratios) each rotor's
  mean square speed and mean dv/dt are kept as well, for one linearisation per window.

Per rotor sample nothing is done unless a report waits for it (the monitor's hot path); per
report, a handful of float operations; the model is evaluated once per window by the
caller. Rotor samples or reports more than ``MAX_GAP_NS`` apart leave the open window out
(the load between them is not known).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

WINDOW_S = 1.0
"""A window: two segments of at least half of this each (one to two seconds in all)."""
HALF_NS = int(WINDOW_S * 1e9 / 2)
MAX_GAP_NS = 2_000_000_000
"""Rotor samples or reports further apart than this: the window is left out (2 s: rotor
data at 1 Hz still teach)."""
NS = 1e9


@dataclass(frozen=True)
class Segment:
    """One half of a window: time means from one report to another."""

    start_ns: int
    end_ns: int
    regressors: tuple[float, float, float, float]
    """Time mean of sum_r (1, v, v^2, dv/dt) over the turning rotors (``current_regressors``)."""
    measured_a: float
    """Time mean of the measured current (the trapezoid of the reports)."""
    intervals: int
    """Report intervals in it (its reports less one)."""
    stale: bool
    """A frozen sensor's reading in it."""
    rotor_ms: tuple[float, ...] | None = None
    """The power balance only: each rotor's time mean of v^2 ..."""
    rotor_accel: tuple[float, ...] | None = None
    """... of dv/dt ..."""
    rotor_spinning: tuple[bool, ...] | None = None
    """... and whether it turned at all."""

    @property
    def duration_s(self) -> float:
        return (self.end_ns - self.start_ns) / NS


@dataclass(frozen=True)
class CurrentWindow:
    """Two consecutive segments, and the comm load and pack voltage at the window's end."""

    first: Segment
    second: Segment
    comm_a: float = 0.0
    pack_v: float | None = None

    @property
    def end_ns(self) -> int:
        return self.second.end_ns

    @property
    def duration_s(self) -> float:
        return (self.second.end_ns - self.first.start_ns) / NS

    @property
    def intervals(self) -> int:
        return self.first.intervals + self.second.intervals

    @property
    def stale(self) -> bool:
        return self.first.stale or self.second.stale

    def _mean(self, a: float, b: float) -> float:
        d1, d2 = self.first.duration_s, self.second.duration_s
        return (a * d1 + b * d2) / (d1 + d2)

    @property
    def measured_a(self) -> float:
        return self._mean(self.first.measured_a, self.second.measured_a)

    @property
    def regressors(self) -> tuple[float, float, float, float]:
        a, b = self.first.regressors, self.second.regressors
        return (
            self._mean(a[0], b[0]),
            self._mean(a[1], b[1]),
            self._mean(a[2], b[2]),
            self._mean(a[3], b[3]),
        )

    def rotors(self) -> tuple[list[float], list[float], list[bool]]:
        """Per rotor (the power balance): the rms speed, the mean dv/dt, whether it turned."""
        f, s = self.first, self.second
        assert f.rotor_ms is not None and s.rotor_ms is not None
        assert f.rotor_accel is not None and s.rotor_accel is not None
        assert f.rotor_spinning is not None and s.rotor_spinning is not None
        speeds = [
            math.sqrt(max(self._mean(a, b), 0.0))
            for a, b in zip(f.rotor_ms, s.rotor_ms, strict=True)
        ]
        accels = [self._mean(a, b) for a, b in zip(f.rotor_accel, s.rotor_accel, strict=True)]
        spinning = [a or b for a, b in zip(f.rotor_spinning, s.rotor_spinning, strict=True)]
        return speeds, accels, spinning


Row = tuple[float, float, float, float]


def regressor_row(
    speeds: Sequence[float], accels: Sequence[float], spinning: Sequence[bool]
) -> Row:
    """sum_r of :func:`~uav_energy.model.motor.current_regressors` (turning rotors' count,
    sum v, sum v^2, sum dv/dt), in plain floats."""
    n = sv = sv2 = sa = 0.0
    for v, a, on in zip(speeds, accels, spinning, strict=True):
        if on:
            sa += a
            if v > 0.0:
                n += 1.0
                sv += v
                sv2 += v * v
    return (n, sv, sv2, sa)


RotorRow = list[tuple[float, float, bool]]


def _per_rotor(
    speeds: Sequence[float], accels: Sequence[float], spinning: Sequence[bool]
) -> RotorRow:
    return [
        (v * v if v > 0.0 else 0.0, a, on)
        for v, a, on in zip(speeds, accels, spinning, strict=True)
    ]


class WindowAccumulator:
    """Averages the reports and the rotors' regressors at their instants into windows."""

    def __init__(self, per_rotor: bool = False) -> None:
        self.per_rotor = per_rotor
        self.rotors = 0
        """How many rotors the last report's rotor sample had."""
        self.closed: Segment | None = None
        """The last segment closed (for whoever wants each; the caller clears it)."""
        self._pending: tuple[int, float, bool, float, float | None, int, Row, RotorRow] | None = (
            None
        )
        self._restart()

    def _restart(self) -> None:
        """Leave everything open out: the next report starts a new window."""
        self._acc = [0.0, 0.0, 0.0, 0.0]
        self._acc_rot: list[list[float]] = []
        self._spun: list[bool] = []
        self._seg_start = 0
        self._measured_as = 0.0
        self._intervals = 0
        self._stale = False
        self._last: tuple[int, float, Row, RotorRow] | None = None
        self._first: Segment | None = None

    @property
    def pending(self) -> bool:
        return self._pending is not None

    # --- the reports and the rotors around them -------------------------------------------
    def report(
        self,
        t_ns: int,
        current_a: float,
        stale: bool,
        comm_a: float,
        pack_v: float | None,
        rotors_ns: int,
        speeds: Sequence[float],
        accels: Sequence[float],
        spinning: Sequence[bool],
    ) -> CurrentWindow | None:
        """A battery report (finite, not a sentinel) at ``t_ns``, after the rotor sample of
        ``rotors_ns`` (its speeds): the window it completes, if it does. A report between
        two rotor samples waits for the second (:meth:`rotor`): the rotors are interpolated
        to its instant."""
        window = None
        if self._pending is not None:  # rotors slower than the reports: the last one's held
            p = self._pending
            self._pending = None
            window = self._feed(p[0], p[1], p[2], p[3], p[4], p[6], p[7])
        row = regressor_row(speeds, accels, spinning)
        rot = _per_rotor(speeds, accels, spinning) if self.per_rotor else []
        self.rotors = len(speeds)
        if t_ns - rotors_ns > MAX_GAP_NS:
            self._restart()
            return window
        if rotors_ns >= t_ns:
            return self._feed(t_ns, current_a, stale, comm_a, pack_v, row, rot) or window
        self._pending = (t_ns, current_a, stale, comm_a, pack_v, rotors_ns, row, rot)
        return window

    def rotor(
        self,
        t_ns: int,
        speeds: Sequence[float],
        accels: Sequence[float],
        spinning: Sequence[bool],
    ) -> CurrentWindow | None:
        """The rotor sample after a waiting report: the rotors at the report's instant are
        interpolated between the two samples, and the report goes into its window."""
        p = self._pending
        if p is None or t_ns < p[0]:
            return None
        self._pending = None
        t_r, current_a, stale, comm_a, pack_v, t0, row0, rot0 = p
        if t_ns - t0 > MAX_GAP_NS:
            self._restart()
            return None
        row1 = regressor_row(speeds, accels, spinning)
        w = (t_r - t0) / (t_ns - t0) if t_ns > t0 else 1.0
        row = (
            row0[0] + w * (row1[0] - row0[0]),
            row0[1] + w * (row1[1] - row0[1]),
            row0[2] + w * (row1[2] - row0[2]),
            row0[3] + w * (row1[3] - row0[3]),
        )
        rot = rot0
        if self.per_rotor:
            rot1 = _per_rotor(speeds, accels, spinning)
            rot = [
                (a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1]), a[2] or b[2])
                for a, b in zip(rot0, rot1, strict=True)
            ]
        return self._feed(t_r, current_a, stale, comm_a, pack_v, row, rot)

    def _feed(
        self,
        t_ns: int,
        current_a: float,
        stale: bool,
        comm_a: float,
        pack_v: float | None,
        row: Row,
        rot: RotorRow,
    ) -> CurrentWindow | None:
        """One report with the rotors of its instant: the trapezoid of both from the last."""
        last = self._last
        if last is not None and t_ns <= last[0]:
            return None  # not a new report
        if last is None or t_ns - last[0] > MAX_GAP_NS:
            self._restart()
            self._last = (t_ns, current_a, row, rot)
            self._seg_start = t_ns
            return None
        dt = (t_ns - last[0]) / NS
        h = 0.5 * dt
        self._measured_as += (last[1] + current_a) * h
        acc, p = self._acc, last[2]
        acc[0] += (p[0] + row[0]) * h
        acc[1] += (p[1] + row[1]) * h
        acc[2] += (p[2] + row[2]) * h
        acc[3] += (p[3] + row[3]) * h
        if self.per_rotor and len(last[3]) == len(rot):
            if len(self._acc_rot) != len(rot):
                self._acc_rot = [[0.0, 0.0] for _ in rot]
                self._spun = [False] * len(rot)
            for k, (a, b) in enumerate(zip(last[3], rot, strict=True)):
                self._acc_rot[k][0] += (a[0] + b[0]) * h
                self._acc_rot[k][1] += (a[1] + b[1]) * h
                self._spun[k] = self._spun[k] or a[2] or b[2]
        self._intervals += 1
        self._stale = self._stale or stale
        self._last = (t_ns, current_a, row, rot)
        if t_ns - self._seg_start < HALF_NS:
            return None
        return self._close(t_ns, comm_a, pack_v)

    def _close(self, t_ns: int, comm_a: float, pack_v: float | None) -> CurrentWindow | None:
        """The segment up to ``t_ns`` is complete: the window when it is a window's second."""
        dur = (t_ns - self._seg_start) / NS
        acc, acc_rot, spun = self._acc, self._acc_rot, self._spun
        seg = Segment(
            self._seg_start,
            t_ns,
            (acc[0] / dur, acc[1] / dur, acc[2] / dur, acc[3] / dur),
            self._measured_as / dur,
            self._intervals,
            self._stale,
            tuple(r[0] / dur for r in acc_rot) if self.per_rotor else None,
            tuple(r[1] / dur for r in acc_rot) if self.per_rotor else None,
            tuple(spun) if self.per_rotor else None,
        )
        self._acc = [0.0, 0.0, 0.0, 0.0]
        self._acc_rot = [[0.0, 0.0] for _ in acc_rot]
        self._spun = [False] * len(spun)
        self._measured_as, self._intervals, self._stale = 0.0, 0, False
        self._seg_start = t_ns
        self.closed = seg
        first = self._first
        if first is None:
            self._first = seg
            return None
        self._first = None
        return CurrentWindow(first, seg, comm_a, pack_v)
