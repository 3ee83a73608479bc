"""The vehicle's clock, seen from a live link.

Samples must carry *source* time. Over a live link, frames carrying ``time_boot_ms``
(ATTITUDE, GLOBAL_POSITION_INT, LOCAL_POSITION_NED, SYSTEM_TIME, ...) tie the vehicle's boot
clock to our wall clock, and SYSTEM_TIME ties boot time to Unix time. Frames without a
timestamp (ESC telemetry, BATTERY_STATUS) get the vehicle time of the last
timestamped frame (see :meth:`VehicleClock.time_ns`). A vehicle running faster than real
time (the simulator at --speed 10) is then monitored on its own time base; a real vehicle at
1x gives times within a stream period of the receive time. Times never go backwards.
"""

from __future__ import annotations

from typing import Any

NS_PER_MS = 1_000_000
HOLD_S = 0.25


class VehicleClock:
    def __init__(self) -> None:
        self._ref_wall_ns: int | None = None
        self._ref_boot_ms: float | None = None
        self._unix_minus_boot_ns: int | None = None
        self.rate = 1.0
        self._last_ns = 0
        self._first_wall_ns: int | None = None
        self._first_boot_ms: float | None = None

    def observe(self, msg: Any, wall_ns: int) -> None:
        boot = getattr(msg, "time_boot_ms", None)
        kind = msg.get_type()
        if kind == "SYSTEM_TIME":
            unix_us = int(msg.time_unix_usec)
            if unix_us > 0:
                self._unix_minus_boot_ns = unix_us * 1000 - int(msg.time_boot_ms) * NS_PER_MS
        if boot is None or not isinstance(boot, int) or boot <= 0:
            return
        if self._first_wall_ns is None:
            self._first_wall_ns, self._first_boot_ms = wall_ns, float(boot)
        elif wall_ns - self._first_wall_ns > 200 * NS_PER_MS:
            # the long-run rate of the vehicle's clock against ours (1 for a real vehicle)
            rate = (
                (boot - (self._first_boot_ms or 0.0)) * NS_PER_MS / (wall_ns - self._first_wall_ns)
            )
            if 0.01 < rate < 1000:
                self.rate = rate
        self._ref_wall_ns, self._ref_boot_ms = wall_ns, float(boot)
        if self._unix_minus_boot_ns is None:
            self._unix_minus_boot_ns = (
                wall_ns - boot * NS_PER_MS
            )  # no SYSTEM_TIME yet: anchor on ours

    def time_ns(self, wall_ns: int) -> int:
        """Vehicle Unix time for a frame received at ``wall_ns`` (falls back to wall time)."""
        if (
            self._ref_wall_ns is None
            or self._ref_boot_ms is None
            or self._unix_minus_boot_ns is None
        ):
            t = wall_ns
        else:
            boot_ns = self._ref_boot_ms * NS_PER_MS + (wall_ns - self._ref_wall_ns) * self.rate
            t = int(self._unix_minus_boot_ns + boot_ns)
        t = max(t, self._last_ns)
        self._last_ns = t
        return t
