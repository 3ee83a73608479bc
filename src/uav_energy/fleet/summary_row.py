"""A log's row (:class:`~uav_energy.fleet.schema.FlightRow` fields) from what its replay
summarised (:class:`uav_energy.pipeline.RunSummary`) and, with ``--calibrate``, what its
calibration identified. Every figure left null gets its reason in ``not_available``."""

from __future__ import annotations

import json
import math
from datetime import UTC, datetime
from typing import TYPE_CHECKING, Any

from uav_energy.fleet.schema import PHASES, vehicle_id

if TYPE_CHECKING:
    from uav_energy.calibration.calibrate import CalibrationResult
    from uav_energy.pipeline import RunSummary

NOT_IN_SUMMARY = "the replay summary does not give it (this version of uav-energy)"
NOT_CALIBRATED = "not calibrated: give --calibrate (a per-log fit of the pack)"
_SUMMARY_REASONS = {
    "consumed_model_as": "consumed_model_as",
    "consumed_measured_as": "consumed_measured_as",
    "consumed_error_as": "consumed_error_as",
    "current_error_mean_a": "current_error_mean_a",
    "prediction_error_pct": "max_abs_error_pct_after_20pct",
    "truth_empty_time_s": "truth_empty_time_s",
}
_PHASE_KEYS = ("time_s", "energy_j", "charge_as")
_FLIGHT = ("airborne_s", "distance_m", "energy_j", "charge_as", "model_energy_j", "model_charge_as")
"""The summary's figures of the airborne flight (docs/phases.md), by the same names."""


def _number(value: object) -> float | None:
    """A finite float, else None (a NaN is not a figure)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    v = float(value)
    return v if math.isfinite(v) else None


def _plain(value: object) -> object:
    """A vehicle field as a value: ``{"value": .., "origin": ..}`` unwrapped."""
    if isinstance(value, dict):
        return value.get("value")
    return value


def _text(value: object) -> str | None:
    value = _plain(value)
    return None if value is None or value == "" else str(value)


def _time(text: object) -> datetime | None:
    if not isinstance(text, str) or not text:
        return None
    try:
        t = datetime.fromisoformat(text)
    except ValueError:
        return None
    return t.replace(tzinfo=UTC) if t.tzinfo is None else t.astimezone(UTC)


def identity(summary: RunSummary, followed_system_id: int | None) -> dict[str, Any]:
    """The vehicle's identity from the summary's ``vehicle``; the system id the monitor
    followed where the summary names none."""
    v = getattr(summary, "vehicle", None) or {}
    sid = _plain(v.get("system_id"))
    system_id = int(sid) if isinstance(sid, int) else followed_system_id
    uid, board, serial = (_text(v.get(k)) for k in ("autopilot_uid", "board", "serial"))
    return {
        "system_id": system_id,
        "autopilot_uid": uid,
        "board": board,
        "serial": serial,
        "vehicle_id": vehicle_id(system_id, uid, board, serial),
    }


def _phase_fields(summary: RunSummary, why: dict[str, str]) -> dict[str, float | None]:
    phases = getattr(summary, "phases", None)
    out: dict[str, float | None] = {}
    for phase in PHASES:
        figures = phases.get(phase) if isinstance(phases, dict) else None
        for key in _PHASE_KEYS:
            out[f"{phase}_{key}"] = _number((figures or {}).get(key))
    hover = phases.get("hover") if isinstance(phases, dict) else None
    out["hover_current_a"] = _number((hover or {}).get("mean_current_a"))
    out["hover_power_w"] = _number((hover or {}).get("mean_power_w"))
    for name, value in out.items():
        if value is None:
            if not isinstance(phases, dict):
                why[name] = NOT_IN_SUMMARY
            elif name.startswith("hover_") and not (hover or {}).get("time_s"):
                why[name] = "the flight has no hover"
            else:
                why[name] = "the replay summary gives none for this flight"
    return out


def _pack_fields(
    summary: RunSummary, calibration: CalibrationResult | str | None, why: dict[str, str]
) -> dict[str, float | str | None]:
    out: dict[str, float | str | None] = dict.fromkeys(
        (
            "capacity_as",
            "capacity_std_as",
            "internal_resistance_ohm",
            "internal_resistance_std_ohm",
            "drawable_charge_as",
            "drawable_charge_std_as",
        )
    )
    if calibration is None or isinstance(calibration, str):
        reason = NOT_CALIBRATED if calibration is None else calibration
        for key in ("capacity", "internal_resistance"):
            unit = "as" if key == "capacity" else "ohm"
            why[f"{key}_{unit}"] = why[f"{key}_std_{unit}"] = reason
            out[f"{key}_note"] = reason
    else:
        pack = calibration.pack
        for key, unit, note in (
            ("capacity", "as", pack.capacity_note),
            ("internal_resistance", "ohm", pack.internal_resistance_note),
        ):
            est = pack.estimate(f"{key}_{unit}")
            out[f"{key}_note"] = note
            if est is not None and est.identified:
                out[f"{key}_{unit}"] = _number(est.value)
                out[f"{key}_std_{unit}"] = _number(est.std)
            else:
                why[f"{key}_{unit}"] = why[f"{key}_std_{unit}"] = f"calibration: {note}"
    fit = summary.model_fit
    learnt = (fit or {}).get("pack")
    if learnt:
        out["drawable_charge_as"] = _number(learnt.get("drawable_as"))
        out["drawable_charge_std_as"] = _number(learnt.get("drawable_sigma_as"))
    else:
        reason = (
            "the monitor did not learn the vehicle (--adapt off)"
            if fit is None
            else "the monitor learnt nothing of the pack (the log reports no remaining-% steps)"
        )
        why["drawable_charge_as"] = why["drawable_charge_std_as"] = reason
    return out


def row_fields(
    summary: RunSummary,
    *,
    followed_system_id: int | None,
    calibration: CalibrationResult | str | None = None,
) -> dict[str, Any]:
    """The figures of an ok row (``calibration``: the result, the reason it failed, or
    None without ``--calibrate``)."""
    why: dict[str, str] = {}
    truth = summary.truth_profile or {}
    battery = truth.get("battery") or {}
    out: dict[str, Any] = {
        **identity(summary, followed_system_id),
        "start_time": _time(getattr(summary, "start_time_utc", None)),
        "duration_s": _number(summary.log_duration_s),
        **{name: _number(getattr(summary, name, None)) for name in _FLIGHT},
        "consumed_model_as": _number(summary.consumed_model_as),
        "consumed_measured_as": _number(summary.consumed_measured_as),
        **_phase_fields(summary, why),
        "load_source": summary.load_source,
        "current_error_mean_a": _number(summary.current_error_mean_a),
        "consumed_error_as": _number(summary.consumed_error_as),
        **_pack_fields(summary, calibration, why),
        "prediction_error_pct": _number(summary.max_abs_error_pct_after_20pct),
        "truth_empty_time_s": _number(summary.truth_empty_time_s),
        "truth_vehicle": _text(truth.get("name")),
        "truth_capacity_as": _number(battery.get("capacity_as")),
        "truth_internal_resistance_ohm": _number(battery.get("internal_resistance_ohm")),
    }
    warnings = [*summary.import_warnings, *summary.import_problems]
    out["warnings"] = "; ".join(warnings) if warnings else None
    for name, key in _SUMMARY_REASONS.items():
        if out[name] is None:
            why[name] = summary.not_available.get(key, NOT_IN_SUMMARY)
    for name in ("start_time", *_FLIGHT):
        if out[name] is None:
            why.setdefault(name, summary.not_available.get(name, NOT_IN_SUMMARY))
    if out["system_id"] is None:
        why["system_id"] = "no vehicle was heard from"
    for name in ("autopilot_uid", "board", "serial"):
        if out[name] is None:
            why[name] = (
                "the log does not say" if getattr(summary, "vehicle", None) else NOT_IN_SUMMARY
            )
    if not truth:
        for name in ("truth_vehicle", "truth_capacity_as", "truth_internal_resistance_ohm"):
            why[name] = "the log has no truth (a simulator log has)"
    out["not_available"] = json.dumps(dict(sorted(why.items())), sort_keys=True)
    return out
