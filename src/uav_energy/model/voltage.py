"""Pack terminal voltage: not in the paper, needed to talk to ground stations.

KiBaM tracks charge, not voltage. For BATTERY_STATUS and the power-balance current mode
(:mod:`uav_energy.model.power_balance`) we use the simplest LiPo picture that keeps the empty point consistent with KiBaM: the
open-circuit cell voltage falls linearly with the *available* well's fill y1/(omega B),
from 4.2 V (full) to 3.3 V (y1 = 0, the pack is empty), and the terminal voltage sags by
I R_int (R_int = 0 by default: an ideal source, as the paper assumes).
"""

from __future__ import annotations

from uav_energy.model.kibam import KibamState
from uav_energy.model.params import BatteryParams

CELL_FULL_V = 4.2
CELL_EMPTY_V = 3.3
CELL_NOMINAL_V = 3.7


def cell_count(battery: BatteryParams) -> int:
    """Cells in series from the nominal voltage (3.7 V per LiPo cell): 11.1 V -> 3S."""
    return max(1, round(battery.nominal_voltage_v / CELL_NOMINAL_V))


def available_fraction(battery: BatteryParams, state: KibamState) -> float:
    """y1 / (omega B), clipped to [0, 1]: how full the available well is."""
    full = battery.splitting_factor * battery.capacity_as
    return min(max(state.available_charge_as / full, 0.0), 1.0)


def open_circuit_voltage_v(battery: BatteryParams, available_charge_as: float) -> float:
    """The open-circuit voltage at the available well's charge y1 (plain floats: the power
    balance evaluates it within every step): cells x (3.3 V + 0.9 V y1 / (omega B)), y1 /
    (omega B) clipped to [0, 1], so an empty pack stays at 3.3 V per cell."""
    full = battery.splitting_factor * battery.capacity_as
    f = min(max(available_charge_as / full, 0.0), 1.0)
    return cell_count(battery) * (CELL_EMPTY_V + (CELL_FULL_V - CELL_EMPTY_V) * f)


def terminal_voltage_v(
    battery: BatteryParams, state: KibamState, discharge_current_a: float = 0.0
) -> float:
    """Open-circuit voltage from the available well's fill, minus the I R_int sag."""
    ocv = open_circuit_voltage_v(battery, state.available_charge_as)
    return max(0.0, ocv - discharge_current_a * battery.internal_resistance_ohm)
