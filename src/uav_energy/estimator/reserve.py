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


class Reserve:
    """Where the reserve comes from, and how much it is for a pack's drawable charge."""

    def __init__(self, user_fraction: float | None) -> None:
        self.user_fraction = user_fraction
        self.thresholds: dict[str, float] = {}

    def observe_param(self, name: str, value: float) -> bool:
        """Take a vehicle parameter (kept even when it is no usable threshold, so the
        summary can say why it was not used); True when it may change the reserve."""
        if name not in RESERVE_PARAMS:
            return False
        self.thresholds[name] = float(value)
        return self.user_fraction is None and name in (LOW_MAH, LOW_FRACTION)

    def _choice(self, drawable_as: float) -> tuple[float, str]:
        """(the reserve in A s, where it came from) for a pack of ``drawable_as``."""
        if self.user_fraction is not None:
            return self.user_fraction * drawable_as, f"--reserve {self.user_fraction:g} (yours)"
        unusable = []
        mah = self.thresholds.get(LOW_MAH)
        if mah is not None and mah != 0.0:  # 0: ArduPilot's "disabled"
            if math.isfinite(mah) and 0.0 < mah * MAH_AS < drawable_as:
                return (
                    mah * MAH_AS,
                    f"{LOW_MAH} = {mah:g} mAh (the vehicle's low-battery threshold)",
                )
            unusable.append(
                f"{LOW_MAH} = {mah:g} mAh is no reserve of a pack of {drawable_as / MAH_AS:.0f} mAh"
            )
        frac = self.thresholds.get(LOW_FRACTION)
        if frac is not None:
            if math.isfinite(frac) and 0.0 < frac < 1.0:
                return frac * drawable_as, (
                    f"{LOW_FRACTION} = {frac:g} of a pack (the vehicle's low-battery threshold)"
                )
            unusable.append(f"{LOW_FRACTION} = {frac:g} is no fraction in (0, 1)")
        default = DEFAULT_FRACTION * drawable_as
        if unusable:
            return default, f"default {DEFAULT_FRACTION:g} of a pack ({'; '.join(unusable)})"
        volts = [
            f"{k} = {v:g} V"
            for k in ("BATT_LOW_VOLT", "BATT_CRT_VOLT")
            if (v := self.thresholds.get(k, 0.0)) > 0
        ]
        if volts:
            return default, (
                f"default {DEFAULT_FRACTION:g} of a pack (the vehicle's threshold is a "
                f"voltage, {', '.join(volts)}: the model has no voltage curve to turn it "
                "into a charge)"
            )
        return default, (
            f"default {DEFAULT_FRACTION:g} of a pack (the log sets no low-battery threshold)"
        )

    def reserve_as(self, splitting_factor: float, capacity_as: float) -> float:
        """The reserve in A s for a pack whose drawable charge is omega B."""
        if self.user_fraction is not None:  # (the product in the order it always was)
            return self.user_fraction * splitting_factor * capacity_as
        if not self.thresholds:
            return DEFAULT_FRACTION * splitting_factor * capacity_as
        return self._choice(splitting_factor * capacity_as)[0]

    def origin(self, splitting_factor: float, capacity_as: float) -> str:
        return self._choice(splitting_factor * capacity_as)[1]
