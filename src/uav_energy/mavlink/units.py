"""SI values as MAVLink's integer units: each field's scale, clamp and "unknown" value, once.

A MAVLink integer field has a range, and many have a value that means "unknown"
(common.xml): BATTERY_STATUS unused cells UINT16_MAX, unknown current -1, ... A value
given here is rounded and clamped into its field's range (infinity to the end it points
at), and NaN becomes the field's unknown value.
"""

from __future__ import annotations

import math

UINT16_MAX = 65535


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
    return clamp_int(float(deg) * 1e7, -(2**31), 2**31 - 1, unknown=0)


def battery_cells_mv(volts: float) -> list[int]:
    """BATTERY_STATUS ``voltages`` for a pack voltage without cell voltages: the pack in
    cell 0, the others UINT16_MAX (unused); above 65.534 V cell 0 is 65534 and cell 1 the
    remainder (common.xml, BATTERY_STATUS.voltages). NaN: all UINT16_MAX."""
    cells = [UINT16_MAX] * 10
    if math.isnan(float(volts)):
        return cells
    mv = clamp_int(float(volts) * 1000.0, 0, 2 * (UINT16_MAX - 1))
    cells[0] = min(mv, UINT16_MAX - 1)
    if mv > UINT16_MAX - 1:
        cells[1] = mv - (UINT16_MAX - 1)
    return cells


def heading_cdeg(deg: float) -> int:
    """A heading as MAVLink's cdeg in [0, 35999]; UINT16_MAX when unknown (NaN)."""
    d = float(deg)
    return UINT16_MAX if not math.isfinite(d) else clamp_int((d % 360.0) * 100.0, 0, 35999)


__all__ = ["UINT16_MAX", "battery_cells_mv", "clamp_int", "deg_e7", "heading_cdeg"]
