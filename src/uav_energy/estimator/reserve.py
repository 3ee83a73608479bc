"""The reserve the monitor keeps: the user's, else the vehicle's own low-battery threshold
from its parameters, else 10% of a pack's drawable charge.

The vehicle's thresholds (issue 18, "the vehicle from the log"):

- PX4 ``BAT_LOW_THR``: the remaining fraction at which it warns (and, with
  ``COM_LOW_BAT_ACT``, returns); a fraction of the drawable charge here;
- ArduPilot ``BATT_LOW_MAH``: the remaining charge in mAh at which its low-battery failsafe
  (``BATT_FS_LOW_ACT``) acts; 0 = disabled.

The voltage thresholds (``BATT_LOW_VOLT``, ``BATT_CRT_VOLT``) are reported, not used: the
model has no open-circuit voltage curve to turn a voltage into a charge. The critical ones
(``BAT_CRIT_THR``, ``BATT_CRT_MAH``) are reported: the reserve is the first failsafe.
"""

from __future__ import annotations

import math

from uav_energy.samples import RESERVE_PARAMS

DEFAULT_FRACTION = 0.10
MAH_AS = 3.6
LOW_FRACTION = "BAT_LOW_THR"
LOW_MAH = "BATT_LOW_MAH"
REPORTED = RESERVE_PARAMS
"""The failsafe parameters the summary lists when the log has them."""


class Reserve:
    """Where the reserve comes from, and how much it is for a pack's drawable charge."""

    def __init__(self, user_fraction: float | None) -> None:
        self.user_fraction = user_fraction
        self.thresholds: dict[str, float] = {}

    def observe_param(self, name: str, value: float) -> bool:
        """Take a vehicle parameter; True when it changes the reserve."""
        if name not in REPORTED or not math.isfinite(value):
            return False
        before = self._from_log()
        self.thresholds[name] = value
        return self.user_fraction is None and self._from_log() != before

    def _from_log(self) -> tuple[str, float] | None:
        mah = self.thresholds.get(LOW_MAH)
        if mah is not None and mah > 0:
            return LOW_MAH, mah
        frac = self.thresholds.get(LOW_FRACTION)
        if frac is not None and 0 < frac < 1:
            return LOW_FRACTION, frac
        return None

    def reserve_as(self, splitting_factor: float, capacity_as: float) -> float:
        """The reserve in A s for a pack whose drawable charge is omega B (at most all of
        it)."""
        if self.user_fraction is not None:
            return self.user_fraction * splitting_factor * capacity_as
        got = self._from_log()
        if got is None:
            return DEFAULT_FRACTION * splitting_factor * capacity_as
        name, value = got
        if name == LOW_MAH:
            return min(value * MAH_AS, splitting_factor * capacity_as)
        return value * splitting_factor * capacity_as

    def origin(self) -> str:
        if self.user_fraction is not None:
            return f"--reserve {self.user_fraction:g} (yours)"
        got = self._from_log()
        if got is None:
            volts = [
                f"{k} = {v:g} V"
                for k in ("BATT_LOW_VOLT", "BATT_CRT_VOLT")
                if (v := self.thresholds.get(k, 0.0)) > 0
            ]
            if volts:
                return (
                    f"default {DEFAULT_FRACTION:g} of a pack (the vehicle's threshold is a "
                    f"voltage, {', '.join(volts)}: the model has no voltage curve to turn it "
                    "into a charge)"
                )
            return f"default {DEFAULT_FRACTION:g} of a pack (the log sets no low-battery threshold)"
        name, value = got
        unit = " mAh" if name == LOW_MAH else " of a pack"
        return f"{name} = {value:g}{unit} (the vehicle's low-battery threshold)"
