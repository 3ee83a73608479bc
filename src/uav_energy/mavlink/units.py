"""SI values as MAVLink's integer units: each field's scale, clamp and "unknown" value, once.

A MAVLink integer field has a range, and many have a value that means "unknown"
(common.xml). A value given here is rounded and clamped into its field's range (infinity
to the end it points at), and NaN (or None, where a function takes it) becomes the
field's unknown value: current -1 cA; pack voltage, and a cell that is not there,
UINT16_MAX mV; remaining -1 %; consumed charge and energy -1 mAh / hJ; temperature
INT16_MAX cdegC; heading UINT16_MAX cdeg; a position 0 degE7, an altitude 0 mm, a
velocity 0 cm/s; a servo output 0 us (unused).

The message builders (:mod:`uav_energy.mavlink.encode`) are the users: the simulator, the
monitor's publish sink and the importers all reach these through them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

UINT16_MAX = 65535
INT16_MAX = 32767
INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1
UINT32_MAX = 2**32 - 1
CELLS = 10  # BATTERY_STATUS.voltages


def clamp_int(value: float, lo: int, hi: int, *, unknown: int | None = None) -> int:
    """``value`` rounded into [lo, hi]; NaN becomes ``unknown`` (or ``lo`` if none given)."""
    x = float(value)
    if math.isnan(x):
        return lo if unknown is None else unknown
    if math.isinf(x):
        return hi if x > 0 else lo
    return max(lo, min(hi, round(x)))


def deg_e7(deg: float) -> int:
    """Degrees as MAVLink's int32 degE7 (NaN -> 0, MAVLink's "unknown" position)."""
    return clamp_int(float(deg) * 1e7, INT32_MIN, INT32_MAX, unknown=0)


def altitude_mm(metres: float) -> int:
    """An altitude (or any position along an axis) in int32 mm; NaN -> 0."""
    return clamp_int(float(metres) * 1000.0, INT32_MIN, INT32_MAX, unknown=0)


def velocity_cm_s(m_s: float) -> int:
    """A velocity component in int16 cm/s (GLOBAL_POSITION_INT vx, vy, vz); NaN -> 0."""
    return clamp_int(float(m_s) * 100.0, -INT16_MAX, INT16_MAX, unknown=0)


def heading_cdeg(deg: float) -> int:
    """A heading as MAVLink's cdeg in [0, 35999]; UINT16_MAX when unknown (NaN)."""
    d = float(deg)
    return UINT16_MAX if not math.isfinite(d) else clamp_int((d % 360.0) * 100.0, 0, 35999)


def servo_us(us: float) -> int:
    """A servo/motor output pulse width in uint16 us (SERVO_OUTPUT_RAW.servoN_raw); NaN
    (no such output) -> 0, the message's "unused"."""
    return clamp_int(float(us), 0, UINT16_MAX, unknown=0)


def voltage_mv(volts: float) -> int:
    """A pack voltage in uint16 mV (SYS_STATUS.voltage_battery); NaN -> UINT16_MAX."""
    return clamp_int(float(volts) * 1000.0, 0, UINT16_MAX - 1, unknown=UINT16_MAX)


def cells_mv(cell_volts: Sequence[float]) -> list[int]:
    """BATTERY_STATUS ``voltages`` of up to ten cell voltages (more are cut), the cells
    that are not there UINT16_MAX; a NaN cell is UINT16_MAX too."""
    cells = [voltage_mv(v) for v in cell_volts][:CELLS]
    return cells + [UINT16_MAX] * (CELLS - len(cells))


def pack_cells_mv(volts: float) -> list[int]:
    """BATTERY_STATUS ``voltages`` for a pack voltage without cell voltages: the pack in
    cell 0, the others UINT16_MAX (unused); above 65.534 V cell 0 is 65534 and cell 1 the
    remainder (common.xml, BATTERY_STATUS.voltages). NaN: all UINT16_MAX."""
    cells = [UINT16_MAX] * CELLS
    if math.isnan(float(volts)):
        return cells
    mv = clamp_int(float(volts) * 1000.0, 0, 2 * (UINT16_MAX - 1))
    cells[0] = min(mv, UINT16_MAX - 1)
    if mv > UINT16_MAX - 1:
        cells[1] = mv - (UINT16_MAX - 1)
    return cells


def current_ca(current_a: float | None, *, as_logged: bool = False) -> int:
    """A battery current in cA for SYS_STATUS/BATTERY_STATUS: positive discharging, negative
    charging; None or NaN is "not measured" (-1), so a measured -0.01 A goes out as 0.

    ``as_logged`` (the importers) sends a measured current that rounds to -1 cA as -1, as
    the importers always have: kept so that an import stays what it was (issue 16)."""
    if current_a is None or math.isnan(current_a):
        return -1
    ca = clamp_int(current_a * 100.0, -INT16_MAX, INT16_MAX)
    return 0 if ca == -1 and not as_logged else ca


def consumed_count(value: float | None, *, as_logged: bool = False) -> int:
    """A pack's consumed mAh or hJ for BATTERY_STATUS (int32): None or NaN is "not
    provided" (-1), so a pack that took in 1 mAh (or hJ) more than it gave goes out as 0
    (as :func:`current_ca`, and ``as_logged`` the same)."""
    if value is None or math.isnan(value):
        return -1
    count = clamp_int(value, INT32_MIN, INT32_MAX)
    return 0 if count == -1 and not as_logged else count


def battery_remaining(pct: float | None) -> int:
    """Remaining charge in int8 % (0..100); None or NaN is "not estimated" (-1)."""
    if pct is None or math.isnan(pct):
        return -1
    return clamp_int(pct, 0, 100)


def temperature_cdegc(celsius: float) -> int:
    """A temperature in int16 cdegC; 0 or NaN is "no sensor" (INT16_MAX): 0 is what the
    logs hold when there is none (ArduPilot BAT.Temp, PX4 battery and ESC temperatures)."""
    t = float(celsius)
    if not t or math.isnan(t):
        return INT16_MAX
    return clamp_int(t * 100.0, -INT16_MAX, INT16_MAX - 1)


__all__ = [
    "CELLS",
    "INT16_MAX",
    "INT32_MAX",
    "INT32_MIN",
    "UINT16_MAX",
    "UINT32_MAX",
    "altitude_mm",
    "battery_remaining",
    "cells_mv",
    "clamp_int",
    "consumed_count",
    "current_ca",
    "deg_e7",
    "heading_cdeg",
    "pack_cells_mv",
    "servo_us",
    "temperature_cdegc",
    "velocity_cm_s",
    "voltage_mv",
]
