"""Running statistics with exponential forgetting, for irregularly spaced samples."""

from __future__ import annotations

import math


class Ema:
    """Exponentially weighted mean and variance with time constant ``tau_s``; ``count`` is
    the effective number of independent samples in the window (capped by what was seen)."""

    def __init__(self, tau_s: float) -> None:
        self.tau_s = tau_s
        self.value = 0.0
        self._var = 0.0
        self.count = 0
        self._weight = 0.0

    def update(self, x: float, dt: float) -> None:
        if not math.isfinite(x) or dt < 0:
            return
        if self.count == 0:
            self.value, self._var, self.count, self._weight = x, 0.0, 1, 1.0
            return
        a = 1.0 - math.exp(-dt / self.tau_s) if dt > 0 else 0.0
        diff = x - self.value
        self.value += a * diff
        self._var = (1.0 - a) * (self._var + a * diff * diff)
        self.count += 1
        self._weight = min(self._weight * (1.0 - a) + 1.0, self.count)

    def variance(self) -> float:
        return self._var

    @property
    def effective_count(self) -> float:
        return self._weight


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
