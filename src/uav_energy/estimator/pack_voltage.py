"""The flying pack placed from its voltage, when its first report says nothing else.

A report with no remaining % and no coulomb counter still carries the pack's voltage. With
the profile's open-circuit voltage curve (``[battery] ocv_cell_v`` at ``ocv_soc``) a resting
voltage is a fill y1 / (omega B): read backwards through the curve
(:func:`uav_energy.model.voltage.fill_from_open_circuit_v`). At rest means the current is
below ``REST_C_RATE`` of 1C or the vehicle says it is disarmed; under load the terminal
voltage has sagged by I R_int, added back when the profile gives R_int (else the sag is
unknown and the pack is kept full, said so). The placement's 1-sigma is the curve's slope
times the voltage's uncertainty: its resolution (BATTERY_STATUS sends whole mV per cell),
the sensor's noise and, under load, a quarter of the sag (R_int is a rating, not a
measurement). The pack filter (:mod:`.pack_fit`) takes it as its prior, so a later remaining
% refines it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from uav_energy.model.params import BatteryParams
from uav_energy.model.voltage import cell_count, fill_from_open_circuit_v

REST_C_RATE = 0.02
"""A current below 2% of 1C (0.2 A for a 10 Ah pack) sags a pack by a few mV: at rest."""
RESOLUTION_V = 0.001
"""BATTERY_STATUS's cell voltages are whole mV."""
SENSOR_NOISE_V = 0.02
"""A flight controller's pack voltage within ~20 mV (its divider and ADC), one sigma."""
SAG_REL_SIGMA = 0.25
"""R_int is the profile's figure; the sag it predicts is within a quarter."""
MAX_FILL_SIGMA = 0.5


@dataclass(frozen=True)
class VoltagePlacement:
    """The pack's fill from its voltage and how sure, or why it was not placed."""

    fill: float | None
    """y1 / (omega B), or None: not placed (``why`` says why)."""
    sigma: float
    """1-sigma of ``fill``."""
    why: str
    """What the placement rests on (for the summary's "vehicle learnt" row)."""


def place_from_voltage(
    battery: BatteryParams, pack: int, pack_v: float, current_a: float, disarmed: bool
) -> VoltagePlacement:
    """Where pack ``pack`` stands by its voltage ``pack_v`` under ``current_a`` (NaN: not
    measured; ``disarmed``: the vehicle says its motors are off)."""
    if not battery.ocv_soc:
        return VoltagePlacement(
            None,
            0.0,
            f"pack {pack} starts full: its first report gives a voltage but no remaining %, "
            "and the profile has no open-circuit voltage curve "
            "([battery] ocv_cell_v at ocv_soc) to read it through",
        )
    one_c_a = battery.capacity_as / 3600.0
    at_rest = disarmed or (math.isfinite(current_a) and abs(current_a) < REST_C_RATE * one_c_a)
    sag_v = 0.0
    if not at_rest:
        r = battery.internal_resistance_ohm
        if r <= 0.0 or not math.isfinite(current_a):
            what = (
                "its current is not measured"
                if not math.isfinite(current_a)
                else (
                    f"it draws {current_a:.1f} A and the profile gives no internal resistance "
                    "(battery.internal_resistance_ohm) to correct the sag"
                )
            )
            return VoltagePlacement(
                None,
                0.0,
                f"pack {pack} starts full: its first report gives a voltage but no remaining %, "
                "not at rest "
                f"({what})",
            )
        sag_v = current_a * r
    ocv_v = pack_v + sag_v
    fill, slope = fill_from_open_circuit_v(battery, ocv_v)
    n = cell_count(battery)
    sigma_v = math.sqrt(
        n * RESOLUTION_V**2 / 12.0 + SENSOR_NOISE_V**2 + (SAG_REL_SIGMA * sag_v) ** 2
    )
    sigma = min(abs(slope) * sigma_v, MAX_FILL_SIGMA)
    how = "at rest" if sag_v == 0.0 else f"{sag_v:.2f} V sag at {current_a:.1f} A added back"
    return VoltagePlacement(
        fill,
        sigma,
        f"pack {pack} placed at {100 * fill:.0f}% +- {100 * sigma:.1f}% from its voltage "
        f"{pack_v:.2f} V ({how}) through the profile's open-circuit voltage curve",
    )
