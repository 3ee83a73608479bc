"""What validation found: the error figures of the model and of the baseline, their
comparison and verdict, the series behind them, and the result as a dict and as lines."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uav_energy.calibration.calibrate import CalibrationResult
from uav_energy.calibration.checks import Truth
from uav_energy.estimator import load_source as rung
from uav_energy.model.load import CurrentMode
from uav_energy.model.params import VehicleParams

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ErrorFigures:
    """Model minus measured over the validated part."""

    mean_abs: float
    max_abs: float
    at_end: float
    samples: int

    @classmethod
    def of(cls, error: FloatArray) -> ErrorFigures | None:
        e = np.asarray(error, dtype=float)
        e = e[np.isfinite(e)]
        if len(e) == 0:
            return None
        return cls(float(np.mean(np.abs(e))), float(np.max(np.abs(e))), float(e[-1]), len(e))


@dataclass(frozen=True)
class Comparison:
    quantity: str
    unit: str
    model: ErrorFigures | None
    baseline: ErrorFigures | None
    baseline_name: str
    measured_end: float | None
    """The measured value at the end of the validated part (for a relative figure)."""
    rung: str = rung.ESC_RPM
    """The rung the model's load came from (:mod:`uav_energy.estimator.load_source`)."""
    verdict: str = ""
    """The model against the baseline on the mean |error|, or why it is not a comparison."""
    note: str = ""


def verdict_of(
    model: ErrorFigures | None, baseline: ErrorFigures | None, not_a_comparison: str = ""
) -> str:
    if not_a_comparison:
        return f"not a comparison: {not_a_comparison}"
    if model is None or baseline is None:
        return (
            "n/a: the validated part holds no measurement to compare with (the figures "
            "above are n/a for that reason; a smaller --fit-fraction leaves more)"
        )
    if model.mean_abs <= baseline.mean_abs:
        return "model no worse than the baseline (mean |error|)"
    return "model WORSE than the baseline (mean |error|)"


@dataclass(frozen=True)
class ValidationSeries:
    """Time series behind the figures (seconds since the log's start)."""

    current_time_s: FloatArray
    measured_current_a: FloatArray
    model_current_a: FloatArray
    baseline_current_a: float
    time_s: FloatArray
    measured_consumed_as: FloatArray
    model_consumed_as: FloatArray
    baseline_consumed_as: FloatArray
    model_remaining_s: FloatArray
    baseline_remaining_s: FloatArray
    truth_remaining_s: FloatArray | None


@dataclass(frozen=True)
class ValidationResult:
    source: str
    rotor_source: str
    """What the user allowed (auto, commands, current)."""
    rung: str
    """The rung that drove most of the validated part's predictions."""
    rung_shares: dict[str, float]
    """The share of the validated part's predictions on each rung."""
    warnings: tuple[str, ...]
    """One line each: why (part of) the result cannot be trusted."""
    truth: Truth
    truth_reason: str
    current_mode: CurrentMode
    fit_window_s: tuple[float, float] | None
    window_s: tuple[float, float]
    calibration: CalibrationResult | None
    vehicle: VehicleParams
    current: Comparison
    consumed: Comparison
    remaining: Comparison | None
    remaining_note: str
    notes: tuple[str, ...]
    series: ValidationSeries


def result_dict(v: ValidationResult) -> dict[str, Any]:
    from dataclasses import asdict

    from uav_energy.calibration.report import report_dict

    def comp(c: Comparison | None) -> dict[str, Any] | None:
        if c is None:
            return None
        return {
            "quantity": c.quantity,
            "unit": c.unit,
            "model": None if c.model is None else asdict(c.model),
            "baseline": None if c.baseline is None else asdict(c.baseline),
            "baseline_name": c.baseline_name,
            "measured_end": c.measured_end,
            "rung": c.rung,
            "verdict": c.verdict,
            "note": c.note,
        }

    return {
        "source": v.source,
        "rotor_source": v.rotor_source,
        "rung": v.rung,
        "rung_reason": rung.WHY.get(v.rung, ""),
        "rung_shares": v.rung_shares,
        "warnings": list(v.warnings),
        "truth": v.truth,
        "truth_reason": v.truth_reason,
        "current_mode": v.current_mode,
        "fit_window_s": None if v.fit_window_s is None else list(v.fit_window_s),
        "window_s": list(v.window_s),
        "current": comp(v.current),
        "consumed": comp(v.consumed),
        "remaining": comp(v.remaining),
        "remaining_note": v.remaining_note,
        "notes": list(v.notes),
        "calibration": None if v.calibration is None else report_dict(v.calibration),
        "profile_name": v.vehicle.name,
    }


def result_lines(v: ValidationResult) -> list[str]:
    name = Path(v.source).name
    a, b = v.window_s
    if v.fit_window_s is not None:
        f0, f1 = v.fit_window_s
        head = (
            f"validation of {name}: "
            f"{'calibrated' if v.calibration is not None else 'learnt online'} on "
            f"{f0:.1f}-{f1:.1f} s, validated on the held-out "
            f"{a:.1f}-{b:.1f} s ({b - a:.1f} s)"
        )
    else:
        head = f"validation of {name} with profile {v.vehicle.name!r}: {a:.1f}-{b:.1f} s"
    truth = "the ESC current sum" if v.truth == "esc" else "the battery current"
    out = [head + f"; measured = {truth} (--truth {v.truth}; {v.truth_reason})"]
    out.append(f"load from: {v.rung} ({rung.WHY.get(v.rung, '')}; --rotor-source {v.rotor_source})")
    out += list(v.warnings)
    out += [f"  {n}" for n in v.notes]
    out.append(f"{'':<42}{'physics model':>16}{'current-only baseline':>24}")
    for c in (v.current, v.consumed, v.remaining):
        if c is None:
            continue
        out.append(f"{c.quantity} ({c.unit}) [{c.rung}]; baseline: {c.baseline_name}")
        for label, attr in (
            ("mean |error|", "mean_abs"),
            ("max |error|", "max_abs"),
            ("error at the end", "at_end"),
        ):
            m = getattr(c.model, attr) if c.model else math.nan
            bl = getattr(c.baseline, attr) if c.baseline else math.nan
            extra = ""
            if attr == "at_end" and c.measured_end and c is v.consumed:
                extra = f"   (measured {c.measured_end:.4g} {c.unit}: {100 * m / c.measured_end:+.1f}% vs {100 * bl / c.measured_end:+.1f}%)"
            out.append(f"  {label:<40}{_figure(m):>16}{_figure(bl):>24}{extra}")
        if c.note:
            out.append(f"  ({c.note})")
        out.append(f"  verdict: {c.verdict}")
    if v.remaining is None:
        out.append(v.remaining_note)
    else:
        out.append(f"  ({v.remaining_note})")
    return out


def _figure(x: float) -> str:
    return "n/a" if math.isnan(x) else f"{x:.4g}"
