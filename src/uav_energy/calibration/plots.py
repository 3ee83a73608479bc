"""PNG figures of a calibration and of a validation (matplotlib, no pyplot state).

Power is shown as voltage x current with the *measured* voltage (the ESC's supply, or the
pack's): the fit is a current fit, so measured power = V i_measured and fitted power =
V i_fitted, and their difference is the current residual scaled to watts.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from uav_energy.calibration.calibrate import CalibrationResult
from uav_energy.calibration.fit_motor import steady_current_curve_a
from uav_energy.calibration.validation_result import ValidationResult
from uav_energy.outputs import save_figure


def _figure(rows: int, height: float):  # type: ignore[no-untyped-def]
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, height))
    axes = fig.subplots(rows, 1)
    return fig, axes


def _save(fig, path: str | Path) -> Path:  # type: ignore[no-untyped-def]
    fig.tight_layout()
    save_figure(fig, path, dpi=110)  # written beside, renamed into place when complete
    return Path(path)


def calibration_figure(result: CalibrationResult, path: str | Path) -> Path:
    """Measured vs fitted power over time (summed per sample time) and against rotor speed."""
    m = result.motor
    pts = m.points
    fit = m.current
    volts = np.where(np.isfinite(pts.supply_v), pts.supply_v, result.base.battery.nominal_voltage_v)
    measured = volts * pts.current_a
    fitted = volts * fit.fitted
    fig, (ax_t, ax_v) = _figure(2, 8.0)
    # over time: sum over rotors at each (log, time)
    offset = 0.0
    for fi in np.unique(pts.flight_index):
        sel = pts.flight_index == fi
        t = pts.time_s[sel]
        keys, inverse = np.unique(t, return_inverse=True)
        pm = np.bincount(inverse, weights=measured[sel])
        pf = np.bincount(inverse, weights=fitted[sel])
        first = fi == pts.flight_index.min()
        ax_t.plot(
            keys + offset, pm, ".", ms=2.5, color="tab:blue", label="measured" if first else None
        )
        ax_t.plot(
            keys + offset, pf, "-", lw=0.9, color="tab:red", label="fitted" if first else None
        )
        offset += float(keys[-1]) + 5.0 if len(keys) else 0.0
    what = (
        "ESC supply voltage x ESC current, summed over rotors"
        if pts.truth == "esc"
        else ("pack voltage x battery current")
    )
    ax_t.set_xlabel("time (s)" + (" (logs one after another)" if len(result.sources) > 1 else ""))
    ax_t.set_ylabel("power (W)")
    ax_t.set_title(f"{what}: residual RMS {fit.rms:.3g} A, R^2 {fit.r_squared:.4g}", fontsize=9)
    ax_t.legend(fontsize=8)
    ax_t.grid(True, alpha=0.3)
    used = fit.used
    ax_v.plot(pts.speed_rad_s[used], measured[used], ".", ms=2.0, alpha=0.5, label="measured")
    if np.any(~used):
        ax_v.plot(
            pts.speed_rad_s[~used], measured[~used], "x", ms=3.0, color="grey", label="outliers"
        )
    v = np.linspace(float(np.min(pts.speed_rad_s)), float(np.max(pts.speed_rad_s)), 200)
    per_rotor = steady_current_curve_a(m, v)
    scale = float(np.median(volts))
    if pts.truth == "battery":
        per_rotor = per_rotor * 4.0  # four rotors at the mean speed
    ax_v.plot(
        v, scale * per_rotor, "-", color="tab:red", label=f"fitted, dv/dt = 0, at {scale:.1f} V"
    )
    ax_v.set_xlabel(
        "rotor speed (rad/s)" + (" (mean of the rotors)" if pts.truth == "battery" else "")
    )
    ax_v.set_ylabel("power (W)" + (" per rotor" if pts.truth == "esc" else ""))
    ax_v.legend(fontsize=8)
    ax_v.grid(True, alpha=0.3)
    return _save(fig, path)


def validation_figure(result: ValidationResult, path: str | Path) -> Path:
    s = result.series
    rows = 3 if s.truth_remaining_s is not None else 2
    fig, axes = _figure(rows, 3.2 * rows)
    ax = axes[0]
    ax.plot(s.current_time_s, s.measured_current_a, ".", ms=2.5, label="measured")
    ax.plot(s.current_time_s, s.model_current_a, "-", lw=0.9, label="physics model")
    ax.axhline(
        s.baseline_current_a, color="tab:green", ls="--", lw=1.0, label="current-only baseline"
    )
    ax.set_ylabel("current (A)")
    title = "held-out part" if result.fit_window_s is not None else "whole log"
    ax.set_title(f"{Path(result.source).name}: {title}, --truth {result.truth}", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    ax = axes[1]
    ax.plot(s.time_s, s.measured_consumed_as, "-", lw=1.5, label="measured")
    ax.plot(s.time_s, s.model_consumed_as, "-", lw=1.0, label="physics model")
    ax.plot(s.time_s, s.baseline_consumed_as, "--", lw=1.0, label="current-only baseline")
    ax.set_ylabel("consumed charge (As)")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    if s.truth_remaining_s is not None:
        ax = axes[2]
        ax.plot(s.time_s, s.truth_remaining_s, "-", lw=1.5, label="truth")
        ax.plot(s.time_s, s.model_remaining_s, "-", lw=1.0, label="physics model (KiBaM)")
        ax.plot(s.time_s, s.baseline_remaining_s, "--", lw=1.0, label="remaining / 50 s average")
        ax.set_ylabel("remaining flight time (s)")
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time since the log's start (s)")
    return _save(fig, path)
