"""The measured battery current learnt per flight phase (the current-only rung, issue 18).

With no rotor speed the monitor knows the vehicle's load only from its battery current. A
mission alternates hover, cruise, climb and descent; one scale of the model's currents
(the averaged load over the model's hover current) carries the mix of the last 50 s into
every phase. :class:`PhaseCurrents` keeps instead the time-weighted mean of the measured
current in each phase the vehicle has flown, with its spread: the phase of an instant by
:func:`~uav_energy.estimator.phases.phase_of` (from the position samples' velocity), the
cruise binned by horizontal speed (:data:`CRUISE_BIN_M_S`), the current held from one
battery report to the next (zero-order hold, as the packs are driven).

The mission is then priced stage by stage with these currents: a leg's stages split into
the phases the six-stage model flies through (:func:`leg_phase_times_s`: the attitude stages
hold the position, stages 2 and 4 ramp the speed linearly to the leg's peak and back), each
piece at its phase's learnt current; a phase not yet seen (or seen for less than
:data:`MIN_PHASE_S`) at the model's current for that stage times the overall learnt scale,
and the price says so (:attr:`PhasePricing.fallback`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

from uav_energy.estimator.phases import CLIMB_M_S, HOVER_HORIZONTAL_M_S, HOVER_VERTICAL_M_S

CRUISE_BIN_M_S = 2.0
"""The cruise is learnt in bins of this horizontal speed (m/s)."""
MIN_PHASE_S = 5.0
"""A phase seen for less than this is not yet learnt: its current is the model's, scaled."""
MAX_HOLD_S = 2.0
"""A current (or a velocity) older than this is not held: the gap is not learnt from."""

Vec3 = tuple[float, float, float]


def phase_key(vh_m_s: float, vz_m_s: float) -> str:
    """The learnt phase of an instant: ``hover``, ``climb``, ``descent`` or ``cruise
    A-B m/s`` (its horizontal speed's bin); the rule of :func:`.phases.phase_of`."""
    if vh_m_s < HOVER_HORIZONTAL_M_S and abs(vz_m_s) < HOVER_VERTICAL_M_S:
        return "hover"
    if vz_m_s >= CLIMB_M_S:
        return "climb"
    if vz_m_s <= -CLIMB_M_S:
        return "descent"
    return _cruise_key(vh_m_s)


def _cruise_key(vh_m_s: float) -> str:
    k = int(max(vh_m_s, 0.0) // CRUISE_BIN_M_S)
    lo, hi = k * CRUISE_BIN_M_S, (k + 1) * CRUISE_BIN_M_S
    return f"cruise {lo:g}-{hi:g} m/s"


@dataclass(frozen=True)
class PhaseCurrent:
    """One phase as learnt: its time-weighted mean current, the spread (standard
    deviation) of the current about it, and the time it was seen for."""

    mean_a: float
    sd_a: float
    time_s: float


class PhaseCurrents:
    """Time-weighted mean and spread of the measured current per phase (see the module).

    Feed it the measured currents (:meth:`observe_current`) and the velocities
    (:meth:`observe_velocity`) in time order; each interval between two of them is charged
    to the phase and the current that held over it."""

    def __init__(self) -> None:
        self._sums: dict[str, list[float]] = {}
        """phase -> [time s, sum of i dt, sum of i^2 dt]."""
        self._last_ns: int | None = None
        self._current: tuple[int, float] | None = None
        self._phase: tuple[int, str] | None = None

    def _accumulate(self, t_ns: int) -> None:
        last = self._last_ns
        self._last_ns = t_ns if last is None else max(last, t_ns)
        cur, ph = self._current, self._phase
        if last is None or cur is None or ph is None or t_ns <= last:
            return
        limit = MAX_HOLD_S * 1e9
        if last - cur[0] > limit or last - ph[0] > limit:
            return
        dt = (t_ns - last) / 1e9
        if dt > MAX_HOLD_S:
            return
        i = cur[1]
        acc = self._sums.setdefault(ph[1], [0.0, 0.0, 0.0])
        acc[0] += dt
        acc[1] += i * dt
        acc[2] += i * i * dt

    def observe_current(self, t_ns: int, current_a: float) -> None:
        """A measured battery current (A); NaN or negative is not held."""
        self._accumulate(t_ns)
        ok = math.isfinite(current_a) and current_a >= 0.0
        self._current = (t_ns, current_a) if ok else None

    def observe_velocity(self, t_ns: int, velocity_m_s: Vec3 | None) -> None:
        """The vehicle's velocity (ENU, m/s): its phase from now on."""
        self._accumulate(t_ns)
        if velocity_m_s is None or not all(math.isfinite(x) for x in velocity_m_s):
            self._phase = None
            return
        vx, vy, vz = velocity_m_s
        self._phase = (t_ns, phase_key(math.hypot(vx, vy), vz))

    def phases(self) -> dict[str, PhaseCurrent]:
        """Every phase seen, as learnt so far."""
        out = {}
        for key, (t, s1, s2) in self._sums.items():
            if t > 0:
                mean = s1 / t
                out[key] = PhaseCurrent(mean, math.sqrt(max(s2 / t - mean * mean, 0.0)), t)
        return out

    def learnt(self, key: str) -> PhaseCurrent | None:
        """The phase ``key`` if it has been seen for :data:`MIN_PHASE_S` at least."""
        acc = self._sums.get(key)
        if acc is None or acc[0] < MIN_PHASE_S:
            return None
        mean = acc[1] / acc[0]
        return PhaseCurrent(mean, math.sqrt(max(acc[2] / acc[0] - mean * mean, 0.0)), acc[0])


def leg_phase_times_s(
    start_m: Vec3, end_m: Vec3, durations_s: Sequence[float]
) -> list[list[tuple[str, float]]]:
    """The phases a six-stage leg flies through, per stage: (phase, seconds) pieces of each
    of its five stages. Stages 1, 3 and 5 change the attitude in place (hover); stages 2 and
    4 ramp the speed linearly from rest to the peak 2 D / (t2 + t4) and back to rest along
    the leg (``model.trajectory``), so the share of a ramp's time below a speed s is
    s / peak, and the ramp is cut where :func:`phase_key` changes (hover below 1 m/s
    horizontal and 0.5 m/s vertical; climb or descent from 0.5 m/s vertical; cruise in
    2 m/s bins of horizontal speed)."""
    dx, dy, dz = end_m[0] - start_m[0], end_m[1] - start_m[1], end_m[2] - start_m[2]
    distance = math.sqrt(dx * dx + dy * dy + dz * dz)
    t2, t4 = durations_s[1], durations_s[3]
    out: list[list[tuple[str, float]]] = [[("hover", d)] if d > 0 else [] for d in durations_s]
    if not distance > 0 or not t2 + t4 > 0:
        return out
    peak = 2.0 * distance / (t2 + t4)
    h, w = math.hypot(dx, dy) / distance, dz / distance
    ramp = _ramp_shares(peak, h, w)
    for stage, t in ((1, t2), (3, t4)):
        out[stage] = [(key, share * t) for key, share in ramp if share * t > 0]
    return out


def _ramp_shares(peak: float, h: float, w: float) -> list[tuple[str, float]]:
    """(phase, share of the time) of a linear ramp of speed from 0 to ``peak`` along a
    direction with horizontal part ``h`` and vertical part ``w`` (unit vector)."""
    cuts = {0.0, peak}
    limits = [HOVER_HORIZONTAL_M_S / h if h > 0 else math.inf]
    limits.append(HOVER_VERTICAL_M_S / abs(w) if w != 0 else math.inf)
    if w != 0:
        limits.append(CLIMB_M_S / abs(w))
    if h > 0:
        k = 1
        while k * CRUISE_BIN_M_S / h < peak:
            limits.append(k * CRUISE_BIN_M_S / h)
            k += 1
    cuts.update(s for s in limits if 0.0 < s < peak)
    edges = sorted(cuts)
    shares: dict[str, float] = {}
    for a, b in itertools.pairwise(edges):
        mid = 0.5 * (a + b)
        key = phase_key(mid * h, mid * w)
        shares[key] = shares.get(key, 0.0) + (b - a) / peak
    return list(shares.items())


@dataclass(frozen=True)
class PhasePricing:
    """What :class:`StageCurrents` priced with: the phases learnt, and those priced at the
    model's current times the overall scale because they were not yet seen."""

    learnt: tuple[str, ...]
    fallback: tuple[str, ...]
    scale: float

    def note(self) -> str:
        """One line for the mission price's note (adjacent cruise bins joined)."""
        parts = []
        if self.learnt:
            parts.append(f"priced with the currents learnt in {_joined(self.learnt)}")
        if self.fallback:
            parts.append(
                f"{_joined(self.fallback)} not yet flown: the model's current "
                f"x{self.scale:.3g} (the averaged load over the model's hover current)"
            )
        return "; ".join(parts)


class StageCurrents:
    """The pricer's per-phase hook (:func:`~.mission_cost.price_routes`' ``stage_currents``):
    the battery current of each stage of a leg, and of a hold, from the learnt phase
    currents; the model's current times ``scale`` where a phase is not learnt."""

    def __init__(self, phases: PhaseCurrents, scale: float) -> None:
        self._phases = phases
        self.scale = scale
        self._learnt: dict[str, PhaseCurrent | None] = {}
        self.used: dict[str, bool] = {}
        """phase -> learnt (True) or priced by the fallback (False)."""

    def _phase(self, key: str) -> PhaseCurrent | None:
        if key not in self._learnt:
            self._learnt[key] = self._phases.learnt(key)
        found = self._learnt[key]
        self.used[key] = found is not None
        return found

    def leg_currents_a(
        self,
        start_m: Vec3,
        end_m: Vec3,
        durations_s: Sequence[float],
        model_a: Sequence[float],
    ) -> list[float]:
        """The mean battery current of each of the leg's five stages."""
        out = []
        for pieces, d, i_model in zip(
            leg_phase_times_s(start_m, end_m, durations_s), durations_s, model_a, strict=True
        ):
            if not d > 0:
                out.append(i_model * self.scale)
                continue
            q = 0.0
            for key, t in pieces:
                found = self._phase(key)
                q += t * (i_model * self.scale if found is None else found.mean_a)
            out.append(q / d)
        return out

    def hold_current_a(self, model_a: float) -> float:
        """A hold at a waypoint: the hover's learnt current."""
        found = self._phase("hover")
        return model_a * self.scale if found is None else found.mean_a

    def pricing(self) -> PhasePricing:
        keys = sorted(self.used, key=_order)
        return PhasePricing(
            tuple(k for k in keys if self.used[k]),
            tuple(k for k in keys if not self.used[k]),
            self.scale,
        )


def _order(key: str) -> tuple[int, float]:
    fixed = {"hover": 0, "climb": 1, "descent": 2}
    if key in fixed:
        return fixed[key], 0.0
    return 3, float(key.split()[1].split("-")[0])


def _joined(keys: tuple[str, ...]) -> str:
    """Phase keys in order, runs of adjacent cruise bins as one range (cruise 0-6 m/s)."""
    out: list[str] = []
    run: list[float] | None = None
    for key in keys:
        if key.startswith("cruise "):
            lo, hi = (float(x) for x in key.split()[1].split("-"))
            if run is not None and run[1] == lo:
                run[1] = hi
                continue
            if run is not None:
                out.append(f"cruise {run[0]:g}-{run[1]:g} m/s")
            run = [lo, hi]
            continue
        out.append(key)
    if run is not None:
        out.append(f"cruise {run[0]:g}-{run[1]:g} m/s")
    return ", ".join(out)
