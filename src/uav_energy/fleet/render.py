"""The fleet report as text (a table per vehicle) and as one JSON-ready dict."""

from __future__ import annotations

from typing import Any

from uav_energy.fleet.report import FleetReport, FlightLine, VehicleReport
from uav_energy.fleet.trends import Trend


def _pm(value: float | None, std: float | None, scale: float, digits: int) -> str:
    if value is None:
        return "n/a"
    if std is None:
        return f"{value * scale:.{digits}f}"
    return f"{value * scale:.{digits}f} +- {std * scale:.{digits}f}"


def _trend_text(t: Trend, scale: float, unit: str, per: str) -> str:
    if t.slope is None:
        return f"n/a per {per}"  # why: once, after both (vehicle_lines)
    return f"{_pm(t.slope, t.slope_std, scale, 4 if scale > 1 else 1)} {unit} per {per}"


def _start(f: FlightLine) -> str:
    return "n/a" if f.start_time is None else f.start_time.strftime("%Y-%m-%d %H:%M")


def vehicle_lines(v: VehicleReport) -> list[str]:
    starts = [f.start_time for f in v.flights if f.start_time is not None]
    span = f" ({min(starts):%Y-%m-%d} .. {max(starts):%Y-%m-%d})" if starts else ""
    n = len(v.flights)
    out = [f"vehicle {v.vehicle_id}: {n} flight{'' if n == 1 else 's'}{span}"]
    out.append(
        f"  {'#':>3}  {'start (UTC)':<16}  {'R_int (mOhm)':>16}  {'capacity (As)':>16}  "
        f"{'hover (W)':>9}  {'hover (J/min)':>13}  flag"
    )
    for f in v.flights:
        hover_w = "n/a" if f.hover_power_w is None else f"{f.hover_power_w:.1f}"
        per_min = "n/a" if f.hover_energy_per_min_j is None else f"{f.hover_energy_per_min_j:.0f}"
        out.append(
            f"  {f.number:>3}  {_start(f):<16}  "
            f"{_pm(f.internal_resistance_ohm, f.internal_resistance_std_ohm, 1e3, 3):>16}  "
            f"{_pm(f.capacity_as, f.capacity_std_as, 1.0, 0):>16}  {hover_w:>9}  {per_min:>13}  "
            f"{'OUTLIER' if f.outlier else ''}"
        )
    for label, per_flight, per_day, scale, unit in (
        ("internal resistance", v.resistance_per_flight, v.resistance_per_day, 1e3, "mOhm"),
        ("capacity", v.capacity_per_flight, v.capacity_per_day, 1.0, "As"),
    ):
        a = _trend_text(per_flight, scale, unit, "flight")
        b = _trend_text(per_day, scale, unit, "day")
        notes = per_flight.note
        if per_day.note and per_day.note != per_flight.note:
            notes += f"; per day: {per_day.note}"
        out.append(f"  {label} trend  {a}, {b} ({notes})")
    h = v.hover_energy_per_min_per_flight
    out.append(f"  hover energy trend  {_trend_text(h, 1.0, 'J/min', 'flight')} ({h.note})")
    flagged = [f for f in v.flights if f.outlier]
    if flagged:
        for f in flagged:
            out.append(f"  outlier  flight {f.number} ({_start(f)}, {f.source}): {f.outlier}")
    else:
        out.append("  outliers  none")
    out.append(f"  outlier rule  {v.outlier_rule}")
    reasons: dict[str, set[str]] = {}
    for f in v.flights:
        for key, why in f.not_available.items():
            reasons.setdefault(f"{key}: {why}", set()).add(str(f.number))
    for text, numbers in sorted(reasons.items()):
        out.append(f"  n/a  {text} (flights {', '.join(sorted(numbers, key=int))})")
    return out


def report_lines(r: FleetReport) -> list[str]:
    ok = sum(len(v.flights) for v in r.vehicles)
    out = [
        f"{r.path}: {r.rows} rows, {ok} flights used, {len(r.errors)} error rows, "
        f"{len(r.vehicles)} vehicles"
    ]
    for v in r.vehicles:
        out.append("")
        out.extend(vehicle_lines(v))
    if r.errors:
        out.append("")
        out.append(f"error rows ({len(r.errors)}, not used):")
        out.extend(f"  {e.source}: {e.error}" for e in r.errors)
    return out


def _flight_dict(f: FlightLine) -> dict[str, Any]:
    return {
        "number": f.number,
        "source": f.source,
        "start_time": None if f.start_time is None else f.start_time.isoformat(),
        "days": f.days,
        "internal_resistance_ohm": f.internal_resistance_ohm,
        "internal_resistance_std_ohm": f.internal_resistance_std_ohm,
        "capacity_as": f.capacity_as,
        "capacity_std_as": f.capacity_std_as,
        "hover_time_s": f.hover_time_s,
        "hover_power_w": f.hover_power_w,
        "hover_energy_per_min_j": f.hover_energy_per_min_j,
        "outlier": f.outlier,
        "not_available": dict(f.not_available),
    }


def report_dict(r: FleetReport) -> dict[str, Any]:
    return {
        "path": r.path,
        "rows": r.rows,
        "error_rows": [{"source": e.source, "error": e.error} for e in r.errors],
        "vehicles": [
            {
                "vehicle_id": v.vehicle_id,
                "flights": [_flight_dict(f) for f in v.flights],
                "internal_resistance_ohm_per_flight": v.resistance_per_flight.as_dict(),
                "internal_resistance_ohm_per_day": v.resistance_per_day.as_dict(),
                "capacity_as_per_flight": v.capacity_per_flight.as_dict(),
                "capacity_as_per_day": v.capacity_per_day.as_dict(),
                "hover_energy_per_min_j_per_flight": v.hover_energy_per_min_per_flight.as_dict(),
                "outliers": [f.number for f in v.flights if f.outlier],
                "outlier_rule": v.outlier_rule,
            }
            for v in r.vehicles
        ],
    }
