"""Running statistics with exponential forgetting, for irregularly spaced samples."""

from __future__ import annotations

import math


class Ema:
    """Exponentially weighted, time-weighted mean and variance with time constant ``tau_s``,
    normalised by the weight seen so far: from the start it is the plain average of what was
    seen, and after a few ``tau_s`` the average over roughly the last ``tau_s``. ``count`` is
    the number of samples seen."""

    def __init__(self, tau_s: float) -> None:
        self.tau_s = tau_s
        self._s = 0.0
        self._s2 = 0.0
        self._w = 0.0
        self.count = 0
        self._last_dt = -1.0
        self._last_decay = 1.0

    def update(self, x: float, dt: float) -> None:
        self.update_each((x,), dt)

    def update_each(self, xs: tuple[float, ...] | list[float], dt: float) -> None:
        """:meth:`update` with each of ``xs`` in turn, all over the same ``dt`` (a sample's
        rotors) in one call. A non-finite value or a negative ``dt`` is ignored; a zero
        ``dt`` counts as 1 ns of weight (a sample at the same time as the last)."""
        if dt < 0:
            return
        dt = dt or 1e-9
        decay = self._decay(dt)
        s, s2, w, count = self._s, self._s2, self._w, self.count
        for x in xs:
            if not math.isfinite(x):
                continue
            s = s * decay + x * dt
            s2 = s2 * decay + x * x * dt
            w = w * decay + dt
            count += 1
        self._s, self._s2, self._w, self.count = s, s2, w, count

    def _decay(self, dt: float) -> float:
        """exp(-dt / tau), computed once for a run of equal intervals (a sample's rotors)."""
        if dt != self._last_dt:
            self._last_dt = dt
            self._last_decay = math.exp(-dt / self.tau_s)
        return self._last_decay

    @property
    def value(self) -> float:
        return self._s / self._w if self._w > 0 else 0.0

    def variance(self) -> float:
        if self._w <= 0:
            return 0.0
        m = self._s / self._w
        return max(self._s2 / self._w - m * m, 0.0)


class ErrorStats:
    """Model-minus-measured error of a quantity since the start (Welford's running mean and
    variance), and the mean measured magnitude, for relative figures."""

    def __init__(self) -> None:
        self.count = 0
        self.mean = 0.0
        self._m2 = 0.0
        self._magnitude = 0.0
        self.max_abs = 0.0

    def update(self, error: float, measured: float) -> None:
        if not (math.isfinite(error) and math.isfinite(measured)):
            return
        self.count += 1
        delta = error - self.mean
        self.mean += delta / self.count
        self._m2 += delta * (error - self.mean)
        self._magnitude += (abs(measured) - self._magnitude) / self.count
        self.max_abs = max(self.max_abs, abs(error))

    def variance(self) -> float:
        return self._m2 / (self.count - 1) if self.count > 1 else 0.0

    def relative_bias(self) -> float:
        return self.mean / max(self._magnitude, 1e-9)

    def relative_variance(self) -> float:
        return self.variance() / max(self._magnitude, 1e-9) ** 2
