"""Means over fixed windows, for a log's high-rate sensors (an accelerometer logged at
100-1000 Hz): the monitor needs the thrust at ~25 Hz, and a replay of every raw sample
would be slow for nothing."""

from __future__ import annotations

from collections.abc import Sequence

IMU_PERIOD_US = 40_000
"""25 Hz: the accelerometer's mean over 40 ms (its vibration averages out)."""


class WindowMean:
    """The mean of a vector over each ``period_us`` window of the log's clock (windows on a
    fixed grid: exactly one per period): :meth:`add` returns (the window's last sample
    time, its mean) when the first sample of a later window closes it, else None."""

    def __init__(self, period_us: int = IMU_PERIOD_US) -> None:
        self.period_us = period_us
        self._window: int | None = None
        self._last_us = 0
        self._sum: list[float] = []
        self._n = 0

    def add(self, t_us: int, values: Sequence[float]) -> tuple[int, tuple[float, ...]] | None:
        if not all(v == v and abs(v) < 1e6 for v in values):
            return None  # NaN or absurd: left out of the mean
        window = t_us // self.period_us
        out = None
        if self._window is not None and window != self._window and self._n:
            out = (self._last_us, tuple(a / self._n for a in self._sum))
            self._sum, self._n = [], 0
        if not self._sum:
            self._sum = [0.0] * len(values)
        self._sum = [a + float(v) for a, v in zip(self._sum, values, strict=True)]
        self._n += 1
        self._window, self._last_us = window, t_us
        return out
