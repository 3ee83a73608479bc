"""Deterministic wind gusts for the synthetic vehicle (a fault/test input, not physics).

A horizontal gust force made of three sinusoids with seeded directions, periods and
phases; its magnitude never exceeds ``amplitude_n``. The same seed gives the same gusts.
"""

from __future__ import annotations

import math
import random

import numpy as np


class GustModel:
    def __init__(self, amplitude_n: float = 0.0, period_s: float = 8.0, seed: int = 0) -> None:
        if amplitude_n < 0 or not math.isfinite(amplitude_n):
            raise ValueError(f"gust amplitude must be >= 0 N, got {amplitude_n!r}")
        if period_s <= 0:
            raise ValueError(f"gust period must be > 0 s, got {period_s!r}")
        self.amplitude_n = float(amplitude_n)
        rng = random.Random(seed)
        weights = [rng.uniform(0.5, 1.0) for _ in range(3)]
        total = sum(weights)
        self._terms = [
            (
                w / total,
                rng.uniform(0.0, 2.0 * math.pi),  # direction
                period_s * rng.uniform(0.6, 1.6),  # period
                rng.uniform(0.0, 2.0 * math.pi),  # phase
            )
            for w in weights
        ]

    def force_n(self, t: float) -> np.ndarray:
        """The gust force (ENU, N) at time t (s)."""
        if self.amplitude_n == 0.0:
            return np.zeros(3)
        out = np.zeros(3)
        for w, heading, period, phase in self._terms:
            s = w * math.sin(2.0 * math.pi * t / period + phase)
            out[0] += s * math.cos(heading)
            out[1] += s * math.sin(heading)
        return self.amplitude_n * out
