"""A flight controller's low-voltage warning replayed on the logged pack voltage: the
vehicle's own low report where its log does not record the report itself (issue 18, "truth
from the log"; docs/importers.md).

- Betaflight (:func:`betaflight`): the cell count times ``vbat_warning_cell_voltage``; on
  once the voltage has been at or below it less ``vbathysteresis`` for
  ``vbat_duration_for_warning``, off when it is back above it (a sag that recovers).
- ArduPilot (:func:`ardupilot`): ``BATT_LOW_VOLT``, its battery failsafe's first level: on
  once the voltage has stayed below it for ``BATT_LOW_TIMER`` seconds (10 when unset) while
  armed, and latched (ArduPilot does not clear a battery failsafe in flight). Only for the
  raw voltage (``BATT_FS_VOLTSRC`` 0): ArduPilot's sag-compensated resting voltage is not
  reproduced. A DataFlash log records the failsafe itself (ERR), which stands beside this.
"""

from __future__ import annotations

import math
from collections.abc import Mapping


class LowVoltage:
    """One warning's state, fed the voltage in time order (:meth:`update`)."""

    def __init__(
        self,
        threshold_v: float,
        *,
        hysteresis_v: float = 0.0,
        hold_s: float = 0.0,
        latch: bool = False,
        what: str,
    ) -> None:
        self.threshold_v = threshold_v
        self.hysteresis_v = hysteresis_v
        self.hold_s = hold_s
        self.latch = latch
        self.what = what
        """The threshold as the log states it, for the report (``3 cells x 3.50 V``)."""
        self.low = False
        self.first_s: float | None = None
        self.lowest_v = math.inf
        self.longest_below_s = 0.0
        """The longest run at or below the threshold (less the hysteresis) while off."""
        self._below_since: float | None = None

    def update(self, t_s: float, volts_v: float) -> bool:
        """Whether the warning is on after the voltage ``volts_v`` at ``t_s`` (a NaN voltage
        keeps the state)."""
        if not math.isfinite(volts_v):
            return self.low
        self.lowest_v = min(self.lowest_v, volts_v)
        on_at = self.threshold_v - self.hysteresis_v
        if not self.low:
            if volts_v <= on_at:
                if self._below_since is None:
                    self._below_since = t_s
                self.longest_below_s = max(self.longest_below_s, t_s - self._below_since)
                if t_s - self._below_since >= self.hold_s:
                    self.low = True
                    if self.first_s is None:
                        self.first_s = t_s
            else:
                self._below_since = None
        elif not self.latch and volts_v > self.threshold_v:
            self.low, self._below_since = False, None
        return self.low

    def disarmed(self) -> None:
        """The vehicle is disarmed: a run below the threshold starts again when it arms."""
        self._below_since = None

    def describe(self, start_s: float, window: str = "", scope: str = "") -> str:
        """One line for the import report: the rule and when the warning first came on (or
        how close the voltage came)."""
        if self.first_s is not None:
            when = f"first at {self.first_s - start_s:.1f} s into the log"
        elif not math.isfinite(self.lowest_v):
            when = "never reached (no voltage logged)"
        elif self.lowest_v <= self.threshold_v - self.hysteresis_v:
            when = (
                f"never reached (the lowest{window} voltage {self.lowest_v:.2f} V, below the "
                f"threshold for at most {self.longest_below_s:.1f} s at a time)"
            )
        else:
            when = f"never reached (the lowest{window} voltage is {self.lowest_v:.2f} V)"
        hold = f" for {self.hold_s:g} s" if self.hold_s > 0 else ""
        return (
            f"low-voltage warning (BATTERY_STATUS charge_state LOW) at {self.what} = "
            f"{self.threshold_v:.2f} V{hold}{scope}: {when}"
        )


def betaflight(params: Mapping[str, float]) -> LowVoltage | None:
    """Betaflight's warning from the header's values as the importer names them
    (``VBAT_WARN_CELL_V``, ``VBAT_CELL_COUNT``, ``VBAT_HYSTERESIS_V``,
    ``VBAT_WARN_DURATION_S``); None without the warning cell voltage or the cell count."""
    warn_cell, cells = params.get("VBAT_WARN_CELL_V"), params.get("VBAT_CELL_COUNT")
    if not warn_cell or not cells:
        return None
    return LowVoltage(
        warn_cell * cells,
        hysteresis_v=params.get("VBAT_HYSTERESIS_V", 0.0),
        hold_s=params.get("VBAT_WARN_DURATION_S", 0.0),
        what=f"{int(cells)} cells x {warn_cell:.2f} V",
    )


ARDUPILOT_LOW_TIMER_S = 10.0
"""``BATT_LOW_TIMER``'s default."""


def ardupilot(params: Mapping[str, float]) -> tuple[LowVoltage | None, str]:
    """ArduPilot's first battery failsafe level from its parameters, or None and why not
    ("" when the log sets no voltage threshold)."""
    volts = params.get("BATT_LOW_VOLT", 0.0)
    if not volts > 0.0:
        return None, ""
    source = params.get("BATT_FS_VOLTSRC", 0.0)
    if source != 0.0:
        return None, (
            f"BATT_LOW_VOLT {volts:.2f} V is judged on the resting voltage (BATT_FS_VOLTSRC "
            f"{source:g}), which is not reproduced: no low-voltage report from the voltage"
        )
    timer = params.get("BATT_LOW_TIMER", ARDUPILOT_LOW_TIMER_S)
    return LowVoltage(volts, hold_s=timer, latch=True, what="BATT_LOW_VOLT"), ""
