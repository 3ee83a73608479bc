"""A log's row (:class:`~uav_energy.fleet.schema.FlightRow` fields) from what its replay
summarised (:class:`uav_energy.pipeline.RunSummary`) and what its pack told
(:class:`PackFigures`: the fleet's pack health, or with ``--calibrate`` the calibration's
fit). Every figure left null gets its reason in ``not_available``."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import TYPE_CHECKING, Any

from uav_energy.fleet.schema import PHASES, vehicle_id

if TYPE_CHECKING:
    from uav_energy.calibration.calibrate import CalibrationResult
    from uav_energy.fleet.pack_health import PackHealth
    from uav_energy.pipeline import RunSummary

NOT_IN_SUMMARY = "the replay summary does not give it (this version of uav-energy)"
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
            said = summary.not_available.get("phases") if summary.not_available else None
            if said:
                why[name] = said  # the replay's own reason (e.g. no position with velocity)
            elif not isinstance(phases, dict):
                why[name] = NOT_IN_SUMMARY
            elif name.startswith("hover_") and not (hover or {}).get("time_s"):
                why[name] = "the flight has no hover"
            else:
                why[name] = "the replay summary gives none for this flight"
    return out


@dataclass(frozen=True)
class PackFigures:
    """A row's pack columns, from one estimator: the fleet's pack health
    (:mod:`uav_energy.fleet.pack_health`, by default) or ``--calibrate``'s fit."""

    by: str
    """``"pack health"`` or ``"calibration"``."""
    capacity_as: float | None = None
    capacity_std_as: float | None = None
    internal_resistance_ohm: float | None = None
    internal_resistance_std_ohm: float | None = None
    capacity_note: str = ""
    internal_resistance_note: str = ""
    """How each figure was found, or why it is None (the estimator's own words)."""


def pack_not_found(by: str, reason: str) -> PackFigures:
    """The estimator could not read the log at all."""
    return PackFigures(by, capacity_note=reason, internal_resistance_note=reason)


def pack_from_health(health: PackHealth) -> PackFigures:
    r_note, c_note = health.notes
    return PackFigures(
        "pack health",
        _number(health.capacity_as),
        _number(health.capacity_std_as),
        _number(health.internal_resistance_ohm),
        _number(health.internal_resistance_std_ohm),
        c_note,
        r_note,
    )


def pack_from_calibration(result: CalibrationResult) -> PackFigures:
    pack = result.pack
    figures: dict[str, float | None] = {}
    for name, std_name in (
        ("capacity_as", "capacity_std_as"),
        ("internal_resistance_ohm", "internal_resistance_std_ohm"),
    ):
        est = pack.estimate(name)
        identified = est is not None and est.identified
        figures[name] = _number(est.value) if identified and est is not None else None
        figures[std_name] = _number(est.std) if identified and est is not None else None
    return PackFigures(
        "calibration",
        capacity_note=pack.capacity_note,
        internal_resistance_note=pack.internal_resistance_note,
        **figures,
    )


def _pack_fields(
    summary: RunSummary, pack: PackFigures, why: dict[str, str]
) -> dict[str, float | str | None]:
    out: dict[str, float | str | None] = {"pack_from": pack.by}
    for key, unit in (("capacity", "as"), ("internal_resistance", "ohm")):
        value, std = getattr(pack, f"{key}_{unit}"), getattr(pack, f"{key}_std_{unit}")
        note = getattr(pack, f"{key}_note")
        out[f"{key}_{unit}"], out[f"{key}_std_{unit}"], out[f"{key}_note"] = value, std, note
        if value is None:
            why[f"{key}_{unit}"] = f"{pack.by}: {note}"
        if std is None:
            why[f"{key}_std_{unit}"] = (
                f"{pack.by}: {note}"
                if value is None
                else (f"{pack.by}: the figure has no standard error")
            )
    fit = summary.model_fit
    learnt = (fit or {}).get("pack")
    out["drawable_charge_as"] = out["drawable_charge_std_as"] = None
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
    summary: RunSummary, *, followed_system_id: int | None, pack: PackFigures
) -> dict[str, Any]:
    """The figures of an ok row (``pack``: its pack columns, from pack health or
    ``--calibrate``)."""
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
        **_pack_fields(summary, pack, why),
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
