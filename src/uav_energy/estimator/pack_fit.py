"""The packs from the vehicle's own reports: their charge now and what can be drawn.

A vehicle reports, per pack, a remaining % and a consumed charge (its coulomb counter, from
some zero of its own: since boot, since the pack was plugged in). What each tells of the two
KiBaM wells:

- the consumed charge Q is what left the pack: y1 + y2 fell by exactly that (dQ), but it
  says nothing about how full the pack was when the counter started;
- the remaining % is the fill of what can still be drawn, y1 / (omega B) (the flight
  controller's 0% is our empty: y1 = 0); read at the instant it steps (a 1% report carries
  its information where it changes), it is a precise point on that scale;
- together they give the drawable charge omega B: over a drain the fill falls by
  dQ / (omega B), so the slope of fill against Q is 1 / (omega B). The rate constant k moves
  charge between the wells at ~0.03 A here, a tenth of a percent of the flight's current, so
  within a flight omega and B are not separable: omega stays the profile's (said so), B
  follows omega B.

A Kalman filter over (b, a_0 .. a_n-1) with fill_i = a_i - b Q_i: b = 1 / (omega B) is
shared by the packs (one kind of pack), a_i is pack i's fill where its counter reads 0.
Prior: b from the profile with 20% one sigma, a_i from the pack's first report. The charge
of pack i now is then y1_i = (a_i - b Q_i) / b; its uncertainty comes from the covariance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uav_energy.model.params import BatteryParams

PRIOR_DRAWABLE_REL_SIGMA = 0.20
STEP_NOISE = 0.001
"""A remaining % at the report where it stepped: where within the 1% it stepped (rounded or
truncated) is the same offset at every step and goes into a_i; what is left is timing."""
GATE_SIGMA = 5.0
GATE_MIN = 0.03
"""A step more than 5 sigma and 3% off what the counter says: another pack, or its counter
was reset (a battery swap, a reboot); the pack is started again from that report."""
MAX_STEP = 0.011
"""A change of one 1% step (or less, for a finer report) is a step; a larger one is a jump."""
CONVENTION_SIGMA = 0.0029
"""How the flight controller turns its fill into a whole percent (round, truncate, round
up) is not known: the middle of a step is within half a step of each, a uniform 0.5% has
sigma 0.29% of the drawable charge, in every pack alike. It is a bias the filter cannot
see, so the band carries it."""
STATED_REL_SIGMA = 0.10
"""A capacity parameter is what the user typed: the pack's rating, which a used pack gives
within ~10%."""
NOISE_DECAY = 0.97
"""What a noisy stretch taught of the noise fades over ~30 steps."""
PLAUSIBLE = 4.0
"""The drawable charge stays within 1/4 and 4 times the prior: beyond, the reports are not
what this filter reads them as."""
KNOWN_CONVENTION_SIGMA = 0.0005
FRESH_COUNTER = 0.001
"""A counter within 0.1% of the drawable charge of 0 at a pack's first report: it counts
from that pack's start (the rounding can be read from its first step)."""
FIRST_NOISE = 0.006
FIRST_NOISE_FRESH_FULL = 0.003
"""A fresh pack reading 100% is full within half a step."""
"""The first report is anywhere within its 1% step: a uniform 1% has sigma 0.29%; 0.6%
leaves room for a flight controller's own smoothing."""


@dataclass(frozen=True)
class PackFitState:
    drawable_as: float
    """omega B learnt (the charge one pack gives from full to empty)."""
    drawable_sigma_as: float
    prior_drawable_as: float
    prior_source: str
    """Where the prior came from: "profile" or the vehicle's parameter (e.g. BATT_CAPACITY)."""
    steps: int
    """Remaining-% steps used."""
    rounding: str | None
    """How the vehicle rounds its remaining % (learnt from a fresh full pack), or None."""
    packs_seen: tuple[int, ...]

    def as_dict(self) -> dict[str, object]:
        return {
            "drawable_as": self.drawable_as,
            "drawable_sigma_as": self.drawable_sigma_as,
            "prior_drawable_as": self.prior_drawable_as,
            "prior_source": self.prior_source,
            "steps": self.steps,
            "rounding": self.rounding,
            "packs_seen": list(self.packs_seen),
        }


class PackFit:
    def __init__(self, battery: BatteryParams, pack_count: int) -> None:
        drawable = battery.splitting_factor * battery.capacity_as
        self.prior_drawable_as = drawable
        self.prior_source = "profile"
        b0 = 1.0 / drawable
        self.n = pack_count
        self.x = np.zeros(1 + pack_count)
        self.x[0] = b0
        self.P = np.zeros((1 + pack_count, 1 + pack_count))
        self.P[0, 0] = (b0 * PRIOR_DRAWABLE_REL_SIGMA) ** 2
        self._seen = [False] * pack_count
        self._last_fill: list[float | None] = [None] * pack_count
        self.last_q: list[float | None] = [None] * pack_count
        self.steps = 0
        self.resets = 0
        self.noise = STEP_NOISE
        self.placed_now = False
        """The last report placed its pack (a first report, or one after a jump)."""
        self._nis = 1.0
        self._step_q: list[float | None] = [None] * pack_count
        self._full_from_q: list[float | None] = [None] * pack_count
        self._q_same: list[float | None] = [None] * pack_count
        self.rounding: str | None = None
        """How the vehicle rounds its remaining %, once a fresh full pack showed it."""
        self._boundary_shift = 0.0
        self.voltage_tried = [False] * pack_count
        """The pack's first report was read for a voltage placement (once per pack)."""
        self.version = 0
        self._total_cache: tuple[int, tuple[float, float] | None] | None = None

    def observe(self, pack: int, fill: float, consumed_as: float) -> bool:
        """One report of pack ``pack``: its remaining fraction and its counter. True when
        the estimate changed (the first report of a pack, or a step of its remaining %)."""
        if not (0 <= pack < self.n) or not math.isfinite(consumed_as):
            return False
        if not (math.isfinite(fill) and 0.0 <= fill <= 1.0):
            return False
        self.last_q[pack] = consumed_as
        self.placed_now = False
        i = 1 + pack
        if not self._seen[pack]:
            self._seen[pack] = True
            self.placed_now = True
            self._last_fill[pack] = fill
            self._step_q[pack] = consumed_as
            fresh = fill == 1.0 and abs(consumed_as) * self.x[0] < FRESH_COUNTER
            self._full_from_q[pack] = consumed_as if fresh else None
            # a_i such that fill = a_i - b Q now; its uncertainty includes b's through Q
            self.x[i] = fill + self.x[0] * consumed_as
            self.P[i, :] = self.P[0, :] * consumed_as
            self.P[:, i] = self.P[:, 0] * consumed_as
            first = FIRST_NOISE_FRESH_FULL if fresh else FIRST_NOISE
            self.P[i, i] = self.P[0, 0] * consumed_as**2 + first**2
            self.version += 1
            return True
        last = self._last_fill[pack]
        if fill == last:
            self._q_same[pack] = consumed_as  # the last report still at this value
            return False
        self._last_fill[pack] = fill
        last_q = self._step_q[pack]
        self._step_q[pack] = consumed_as
        if last is not None and last_q is not None and (fill - last) * (consumed_as - last_q) > 0:
            # the fill rose while the counter rose (or the reverse): not a coulomb count but
            # an estimate from the voltage, as noisy as this jump
            self.noise = max(self.noise, abs(fill - last))
        if last is not None and abs(fill - last) <= MAX_STEP:
            full_q = self._full_from_q[pack]
            if self.rounding is None and full_q is not None and last == 1.0 and fill < 1.0:
                # the boundary lies between the last report at 100% and this one
                before = self._q_same[pack]
                crossed = consumed_as if before is None else 0.5 * (before + consumed_as)
                self._learn_rounding(crossed - full_q, last - fill)
            # the fill crossed the boundary between the two values: read it as their middle
            # (a flight controller may round, truncate or round up: the middle is at most
            # half a step from any of them, and that offset is the same at every step),
            # moved to where the learnt rounding puts the boundary
            fill = 0.5 * (fill + last) + self._boundary_shift * abs(fill - last)
        self._full_from_q[pack] = None
        self._q_same[pack] = None
        h = np.zeros(1 + self.n)
        h[0] = -consumed_as
        h[i] = 1.0
        nu = fill - float(h @ self.x)
        r = self.noise**2
        s = float(h @ self.P @ h) + r
        if nu * nu > GATE_SIGMA**2 * s and abs(nu) > GATE_MIN:
            # not this pack any more (swapped, or its counter reset): start it again
            self.resets += 1
            self._seen[pack] = False
            return self.observe(pack, fill, consumed_as)
        # the noise the steps show: normalised innovations above 1 mean it is larger
        self._nis = 0.9 * self._nis + 0.1 * (nu * nu / s)
        if self._nis > 2.0:
            self.noise *= math.sqrt(self._nis / 2.0)
            self._nis = 2.0
        k = (self.P @ h) / s
        self.x = self.x + k * nu
        ikh = np.eye(1 + self.n) - np.outer(k, h)
        self.P = ikh @ self.P @ ikh.T + r * np.outer(k, k)
        b_prior = 1.0 / self.prior_drawable_as
        self.x[0] = min(max(self.x[0], b_prior / PLAUSIBLE), b_prior * PLAUSIBLE)
        self.noise = max(STEP_NOISE, self.noise * NOISE_DECAY)
        self.steps += 1
        self.version += 1
        return True

    def place(self, pack: int, fill: float, sigma: float, consumed_as: float) -> bool:
        """Pack ``pack`` placed at ``fill`` +- ``sigma`` by something other than a remaining
        % (its voltage through the profile's curve), as its prior: a later remaining %
        refines it (or, far off, places it again). ``consumed_as``: its counter now (any
        reference when it has none). True when taken."""
        ok = math.isfinite(fill) and math.isfinite(sigma) and math.isfinite(consumed_as)
        if not (0 <= pack < self.n) or self._seen[pack] or not ok:
            return False
        i = 1 + pack
        self._seen[pack] = True
        self.placed_now = True
        self.last_q[pack] = consumed_as
        self._last_fill[pack] = None  # not a remaining %: the next one is no step
        self._step_q[pack] = consumed_as
        self._full_from_q[pack] = None
        self.x[i] = min(max(fill, 0.0), 1.0) + self.x[0] * consumed_as
        self.P[i, :] = self.P[0, :] * consumed_as
        self.P[:, i] = self.P[:, 0] * consumed_as
        self.P[i, i] = self.P[0, 0] * consumed_as**2 + sigma**2
        self.version += 1
        return True

    @property
    def drawable_as(self) -> float:
        return float(1.0 / self.x[0])  # a float: the monitor's KiBaM runs on plain floats

    def set_stated(self, drawable_as: float, source: str) -> bool:
        """The vehicle's own statement of what a pack gives from 100% to 0% (its capacity
        parameter), as the prior instead of the profile's, while no step has been read yet
        (later, the steps know better). True when taken."""
        if self.steps or not (math.isfinite(drawable_as) and drawable_as > 0):
            return False
        b = 1.0 / drawable_as
        self.x[0] = b
        self.P[:] = 0.0
        self.P[0, 0] = (b * STATED_REL_SIGMA) ** 2
        self.prior_drawable_as = drawable_as
        self.prior_source = source
        for p in range(self.n):  # each pack seen again at its last report, on the new scale
            fill, q = self._last_fill[p], self.last_q[p]
            if self._seen[p] and fill is not None and q is not None:
                self._seen[p] = False
                self.observe(p, fill, q)
        self.version += 1
        return True

    def _learn_rounding(self, drawn_as: float, step: float) -> None:
        """A pack that read 100% on a fresh counter stepped down after ``drawn_as``: that
        is where 100% and 99% meet, which says how the vehicle turns its fill into a whole
        percent: at once (it truncates: the boundary is the upper value), after half a step
        (it rounds: the middle) or after a whole step (it rounds up: the lower value)."""
        used = drawn_as * self.x[0] / step  # in steps
        if used < 0.25:
            self.rounding, self._boundary_shift = "truncates", 0.5
        elif used < 0.75:
            self.rounding, self._boundary_shift = "rounds", 0.0
        elif used < 1.5:
            self.rounding, self._boundary_shift = "rounds up", -0.5
        # else: the pack was not full when it said 100%: nothing learnt

    @property
    def convention_sigma(self) -> float:
        """Sigma of where a step's boundary lies, as a fraction of the drawable charge."""
        return CONVENTION_SIGMA if self.rounding is None else KNOWN_CONVENTION_SIGMA

    def packs_seen_any(self) -> bool:
        return any(self._seen)

    def seen(self, pack: int) -> bool:
        return 0 <= pack < self.n and self._seen[pack]

    def available_as(self, pack: int) -> tuple[float, float] | None:
        """(y1, 1-sigma) of pack ``pack`` at its last report, None before one."""
        q = self.last_q[pack] if 0 <= pack < self.n else None
        if q is None or not self._seen[pack]:
            return None
        b, a = self.x[0], self.x[1 + pack]
        if self._last_fill[pack] == 0.0:
            # the vehicle says empty: its 0% is its end (a later report with charge
            # places the pack again, and the monitor then clears its empty)
            return 0.0, 0.0
        y1 = max(float((a - b * q) / b), 0.0)
        g = np.zeros(1 + self.n)
        g[0] = -a / (b * b)
        g[1 + pack] = 1.0 / b
        return y1, math.sqrt(max(float(g @ self.P @ g), 0.0))

    def total_available(self) -> tuple[float, float] | None:
        """(sum of y1 over the packs seen, 1-sigma with their correlation through b), as of
        the last change (computed once per change: a monitor asks at every prediction)."""
        cached = self._total_cache
        if cached is not None and cached[0] == self.version:
            return cached[1]
        value = self._total_available()
        self._total_cache = (self.version, value)
        return value

    def relative_sigma(self) -> float:
        """The drawable charge's relative 1-sigma."""
        b = self.x[0]
        return math.sqrt(max(self.P[0, 0], 0.0)) / b if b > 0 else 0.0

    def _total_available(self) -> tuple[float, float] | None:
        """(sum of y1 over the packs seen, 1-sigma with their correlation through b)."""
        b = self.x[0]
        g = np.zeros(1 + self.n)
        total = 0.0
        any_seen = False
        for p in range(self.n):
            q = self.last_q[p]
            if q is None or not self._seen[p]:
                continue
            any_seen = True
            a = self.x[1 + p]
            total += max(float((a - b * q) / b), 0.0)
            g[0] += -a / (b * b)
            g[1 + p] = 1.0 / b
        if not any_seen:
            return None
        seen = sum(self._seen)
        convention = seen * self.convention_sigma / b  # the same offset in every pack
        return total, math.sqrt(max(float(g @ self.P @ g), 0.0) + convention**2)

    def state(self) -> PackFitState:
        b = self.x[0]
        sigma = math.sqrt(max(self.P[0, 0], 0.0)) / (b * b)
        return PackFitState(
            float(1.0 / b),
            float(sigma),
            self.prior_drawable_as,
            self.prior_source,
            self.steps,
            self.rounding,
            tuple(p for p in range(self.n) if self._seen[p]),
        )
