"""How well the averaged load has foreseen the load that followed, in this flight.

"Remaining flight time at the current load" divides the charge left by the load averaged
over the last ``load_tau_s``; what it cannot know is how the rest of the flight will differ
(a mission alternates cruise and hover). With rotor speeds the current model's own
uncertainty covers that; with the measured current alone (the current-only rung) nothing
does, and a band from the charge alone is far too narrow (on 20 simulated survey flights it
held the truth at 14% of the instants).

:class:`LoadSpread` measures it online: once a second it keeps (time, averaged load, charge
drawn); every ``HORIZON_S`` later it compares the averaged load then with the mean load
actually drawn since, a relative error. Its rms over the flight is the forecast's relative
sigma at that horizon; a longer horizon averages more of the flight, so the sigma falls as
sqrt(horizon / remaining) beyond it (independent stretches), never below
``FLOOR_SHARE`` of it (what persists: a trend, a heavier second half).
"""

from __future__ import annotations

import math
from collections import deque

HORIZON_S = 60.0
PERIOD_S = 1.0
PRIOR_REL_SIGMA = 0.10
"""Before any comparison: the load of a mission's next minute known to 10%."""
MIN_COMPARISONS = 10
FLOOR_SHARE = 0.25


class LoadSpread:
    def __init__(self) -> None:
        self._kept: deque[tuple[float, float, float]] = deque()
        self._sum_sq = 0.0
        self.comparisons = 0

    def update(self, t_s: float, averaged_a: float, drawn_as: float) -> None:
        kept = self._kept
        if kept and t_s - kept[-1][0] < PERIOD_S:
            return
        while kept and t_s - kept[0][0] >= HORIZON_S:
            t0, avg0, q0 = kept.popleft()
            realised = (drawn_as - q0) / (t_s - t0)
            if realised > 0 and avg0 > 0:
                e = (avg0 - realised) / realised
                self._sum_sq += e * e
                self.comparisons += 1
        if math.isfinite(averaged_a) and math.isfinite(drawn_as):
            kept.append((t_s, averaged_a, drawn_as))

    def rms(self) -> float:
        """The relative error of the averaged load over the next ``HORIZON_S`` (rms)."""
        if self.comparisons < MIN_COMPARISONS:
            return PRIOR_REL_SIGMA
        return math.sqrt(self._sum_sq / self.comparisons)

    def relative_sigma(self, horizon_s: float | None) -> float:
        """The load's relative sigma over the next ``horizon_s`` (the remaining time)."""
        r = self.rms()
        if horizon_s is None or not math.isfinite(horizon_s) or horizon_s <= HORIZON_S:
            return r
        return r * max(math.sqrt(HORIZON_S / horizon_s), FLOOR_SHARE)
