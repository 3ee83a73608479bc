"""The fleet report: a flights table (one row per log, the contract of
:mod:`uav_energy.fleet.schema`, written by ``uav-energy batch``) read back per vehicle.

Per vehicle (the row's ``vehicle_id``), its flights in time order (``start_time``; rows
without one after those with one, by source), and from them:

- the internal resistance and the capacity against the flight number and against the days
  since its first flight: weighted linear trends with their uncertainty
  (:func:`uav_energy.fleet.trends.weighted_trend`);
- the energy per minute of hover, ``hover_energy_j / hover_time_s * 60`` (J/min);
- outlier flights: the hover power or the energy per minute of hover beyond
  ``K_SIGMA`` robust sigma of the vehicle's history
  (:func:`uav_energy.fleet.trends.robust_outliers`: a motor or a pack that draws more, or
  less, than its history says).

Rows whose ``status`` is not "ok" are counted and listed with their error, and used for
nothing else. Reading the table needs pyarrow (the ``fleet`` extra).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

from uav_energy.errors import InputError
from uav_energy.fleet.trends import OutlierCheck, Trend, robust_outliers, weighted_trend

EXTRA_HINT = "pip install 'uav-energy[fleet]'"
DAY_S = 86_400.0

REQUIRED_COLUMNS = (
    "source",
    "status",
    "error",
    "vehicle_id",
    "start_time",
    "hover_time_s",
    "hover_energy_j",
    "hover_power_w",
    "internal_resistance_ohm",
    "internal_resistance_std_ohm",
    "capacity_as",
    "capacity_std_as",
)
"""The columns of the row contract this report reads (others are carried, not needed)."""
NOTE_COLUMNS = ("internal_resistance_note", "capacity_note")
"""Optional: how a pack figure was found or why it is null
(:class:`uav_energy.fleet.pack_health.PackHealth` notes). Else a null figure's reason is
taken from the row's ``not_available`` (a JSON object, figure -> why), where it has one."""


@dataclass(frozen=True)
class FlightLine:
    source: str
    start_time: datetime | None
    number: int
    """The flight's place in the vehicle's history, from 0."""
    days: float | None
    """Days since the vehicle's first flight with a start time."""
    internal_resistance_ohm: float | None
    internal_resistance_std_ohm: float | None
    capacity_as: float | None
    capacity_std_as: float | None
    hover_time_s: float | None
    hover_power_w: float | None
    hover_energy_per_min_j: float | None
    outlier: str | None
    """Why the flight stands out from its history, or None."""
    not_available: dict[str, str]
    """Each figure that is None, and why."""


@dataclass(frozen=True)
class VehicleReport:
    vehicle_id: str
    flights: tuple[FlightLine, ...]
    resistance_per_flight: Trend
    resistance_per_day: Trend
    capacity_per_flight: Trend
    capacity_per_day: Trend
    hover_energy_per_min_per_flight: Trend
    """J/min per flight, unweighted (a flight's hover figure carries no std), the outlier
    flights left out."""
    outlier_rule: str


@dataclass(frozen=True)
class ErrorRow:
    source: str
    error: str


@dataclass(frozen=True)
class FleetReport:
    path: str
    rows: int
    vehicles: tuple[VehicleReport, ...]
    errors: tuple[ErrorRow, ...]


def read_rows(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The rows of a flights table as dicts (pyarrow), after checking the columns."""
    try:
        import pyarrow.parquet as pq
    except ImportError:
        raise InputError(
            "reading a flights table needs pyarrow, which is not installed", hint=EXTRA_HINT
        ) from None
    p = Path(path)
    if not p.exists():
        raise InputError(f"{p}: no such file", hint="give the Parquet file uav-energy batch wrote")
    if p.is_dir():
        raise InputError(f"{p} is a directory, not a flights table (.parquet)")
    try:
        table = pq.read_table(p)
    except (OSError, ValueError) as err:  # pyarrow: ArrowInvalid is a ValueError
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise InputError(
            f"{p}: not a readable Parquet file ({first})",
            hint="give the flights table uav-energy batch wrote (--out)",
        ) from None
    missing = [c for c in REQUIRED_COLUMNS if c not in table.column_names]
    if missing:
        raise InputError(
            f"{p}: not a flights table: the columns {', '.join(missing)} are missing",
            hint="give the flights table uav-energy batch wrote (--out)",
        )
    return list(table.to_pylist())


def _number(row: dict[str, Any], key: str) -> float | None:
    v = row.get(key)
    if v is None:
        return None
    try:
        x = float(v)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def _row_reasons(row: dict[str, Any]) -> dict[str, str]:
    """The row's ``not_available`` column (a JSON object: each null figure and why), where
    the table has it."""
    raw = row.get("not_available")
    if isinstance(raw, str) and raw:
        try:
            raw = json.loads(raw)
        except ValueError:
            return {}
    return {str(k): str(v) for k, v in raw.items()} if isinstance(raw, dict) else {}


def _why_null(row: dict[str, Any], reasons: dict[str, str], *keys: str) -> str:
    """Why the first of ``keys`` is null: a note column, else the row's ``not_available``."""
    for key in keys:
        note = row.get(key) if key in NOTE_COLUMNS else reasons.get(key)
        if note:
            return str(note)
    return "the row has no figure and says no reason"


def _flight_figures(row: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {
        k: _number(row, k)
        for k in (
            "internal_resistance_ohm",
            "internal_resistance_std_ohm",
            "capacity_as",
            "capacity_std_as",
            "hover_time_s",
            "hover_energy_j",
            "hover_power_w",
        )
    }
    why = _row_reasons(row)
    na: dict[str, str] = {}
    if out["internal_resistance_ohm"] is None:
        na["internal_resistance_ohm"] = _why_null(
            row, why, NOTE_COLUMNS[0], "internal_resistance_ohm"
        )
    if out["capacity_as"] is None:
        na["capacity_as"] = _why_null(row, why, NOTE_COLUMNS[1], "capacity_as")
    t, e = out["hover_time_s"], out["hover_energy_j"]
    if t is None or e is None:
        out["per_min"] = None
        na["hover_energy_per_min_j"] = "no hover time or energy: " + _why_null(
            row, why, "hover_time_s", "hover_energy_j"
        )
    elif t <= 0:
        out["per_min"] = None
        na["hover_energy_per_min_j"] = "the flight has no hover"
    else:
        out["per_min"] = e / t * 60.0
    if out["hover_power_w"] is None:
        na["hover_power_w"] = _why_null(row, why, "hover_power_w")
    out["na"] = na
    return out


def _order_key(row: dict[str, Any]) -> tuple[int, float, str]:
    t = row.get("start_time")
    if isinstance(t, datetime):
        return (0, t.timestamp(), str(row.get("source")))
    return (1, 0.0, str(row.get("source")))


def _outlier_reason(
    checks: Sequence[tuple[str, str, OutlierCheck, Sequence[float | None]]], i: int
) -> str | None:
    parts = []
    for label, unit, check, values in checks:
        if check.flagged[i]:
            d = check.residual_sigma[i]
            v = values[i]
            parts.append(f"{label} {v:.4g} {unit} is {d:+.1f} robust sigma off its history")
    return "; ".join(parts) or None


def vehicle_report(vehicle_id: str, rows: list[dict[str, Any]]) -> VehicleReport:
    """One vehicle's flights (its "ok" rows) in time order, trends and outliers."""
    rows = sorted(rows, key=_order_key)
    figures = [_flight_figures(r) for r in rows]
    starts = [
        r.get("start_time") if isinstance(r.get("start_time"), datetime) else None for r in rows
    ]
    first = next((s for s in starts if s is not None), None)
    days = [
        None if s is None or first is None else (s - first).total_seconds() / DAY_S for s in starts
    ]
    power = [f["hover_power_w"] for f in figures]
    per_min = [f["per_min"] for f in figures]
    checks = [
        ("hover power", "W", robust_outliers(power), power),
        ("energy per minute of hover", "J/min", robust_outliers(per_min), per_min),
    ]
    lines = tuple(
        FlightLine(
            source=str(r.get("source")),
            start_time=starts[i],
            number=i,
            days=days[i],
            internal_resistance_ohm=f["internal_resistance_ohm"],
            internal_resistance_std_ohm=f["internal_resistance_std_ohm"],
            capacity_as=f["capacity_as"],
            capacity_std_as=f["capacity_std_as"],
            hover_time_s=f["hover_time_s"],
            hover_power_w=f["hover_power_w"],
            hover_energy_per_min_j=f["per_min"],
            outlier=_outlier_reason(checks, i),
            not_available=f["na"],
        )
        for i, (r, f) in enumerate(zip(rows, figures, strict=True))
    )
    numbers = [float(i) for i in range(len(lines))]
    r_val = [f.internal_resistance_ohm for f in lines]
    r_std = [f.internal_resistance_std_ohm for f in lines]
    c_val = [f.capacity_as for f in lines]
    c_std = [f.capacity_std_as for f in lines]
    steady = [None if f.outlier else f.hover_energy_per_min_j for f in lines]  # outliers out
    rule = "; ".join(f"{label}: {check.note}" for label, _, check, _ in checks)
    return VehicleReport(
        vehicle_id,
        lines,
        weighted_trend(numbers, r_val, r_std),
        weighted_trend(days, r_val, r_std),
        weighted_trend(numbers, c_val, c_std),
        weighted_trend(days, c_val, c_std),
        weighted_trend(numbers, steady, [None] * len(lines)),
        rule,
    )


def _vehicle_of(row: dict[str, Any]) -> str:
    vid = row.get("vehicle_id")
    if vid:
        return str(vid)
    sysid = row.get("system_id")
    return f"sys{sysid}" if sysid is not None else "unknown vehicle"


def fleet_report(path: str | os.PathLike[str]) -> FleetReport:
    """Read the flights table at ``path`` and report it per vehicle."""
    rows = read_rows(path)
    errors = tuple(
        ErrorRow(str(r.get("source")), str(r.get("error") or "no message"))
        for r in rows
        if r.get("status") != "ok"
    )
    by_vehicle: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        if r.get("status") == "ok":
            by_vehicle.setdefault(_vehicle_of(r), []).append(r)
    vehicles = tuple(vehicle_report(v, by_vehicle[v]) for v in sorted(by_vehicle))
    return FleetReport(str(path), len(rows), vehicles, errors)
