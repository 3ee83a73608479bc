"""What the dashboard itself is told: refresh rate, history length, colour thresholds and
the replay controls' steps. Plain data with defaults; the monitor's own configuration is
:class:`uav_energy.estimator.config.MonitorConfig`."""

from __future__ import annotations

import math
from dataclasses import dataclass

from uav_energy.errors import ParameterError

SPEED_STEPS = (0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0)


@dataclass(frozen=True)
class DashboardConfig:
    refresh_hz: float = 10.0
    """How often the screen samples the latest state (the ingest rate is independent)."""
    history_length: int = 600
    """Predictions kept for the plots (600 = one minute at the monitor's 10 Hz)."""
    warning_remaining_s: float = 120.0
    """Remaining flight time below this: warning (yellow)."""
    critical_remaining_s: float = 60.0
    """Remaining flight time below this, or return-now latched: critical (red)."""
    warning_margin_s: float = 60.0
    """Mission completion margin below this: warning; an infeasible mission is critical."""
    speed_steps: tuple[float, ...] = SPEED_STEPS
    """Replay speeds that + and - step through (x real time)."""
    seek_step_s: float = 10.0
    """How far left/right seek in a replay (s of log time)."""

    def __post_init__(self) -> None:
        for name in ("refresh_hz", "seek_step_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ParameterError(name, f"must be > 0, got {v!r}")
        if self.history_length < 2:
            raise ParameterError("history_length", f"must be >= 2, got {self.history_length!r}")
        if not self.speed_steps or any(not (math.isfinite(s) and s > 0) for s in self.speed_steps):
            raise ParameterError(
                "speed_steps", f"must be positive speeds, got {self.speed_steps!r}"
            )
        if list(self.speed_steps) != sorted(self.speed_steps):
            raise ParameterError("speed_steps", "must be in increasing order")
        if self.critical_remaining_s > self.warning_remaining_s:
            raise ParameterError("critical_remaining_s", "must not exceed warning_remaining_s")

    def faster(self, speed: float) -> float:
        """The next speed step above ``speed`` (the fastest one stays)."""
        return next((s for s in self.speed_steps if s > speed + 1e-9), self.speed_steps[-1])

    def slower(self, speed: float) -> float:
        """The next speed step below ``speed`` (the slowest one stays)."""
        return next(
            (s for s in reversed(self.speed_steps) if s < speed - 1e-9), self.speed_steps[0]
        )
