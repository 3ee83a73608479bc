"""The fit report: what was fitted to what, each parameter with its uncertainty or the
reason it was kept at the base value, residuals, R^2, and the evidence (ESC vs battery
current, what the ESC voltage is). As text lines and as one JSON-ready dict."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from uav_energy.calibration.calibrate import CalibrationResult
from uav_energy.calibration.fit_motor import MOTOR_FIELDS, describe_torque_constant
from uav_energy.calibration.lsq import Estimate, LinearFit
from uav_energy.calibration.plausibility import check_dict


def _g(x: float | None, digits: int = 4) -> str:
    if x is None or not math.isfinite(x):
        return "n/a"
    return f"{x:.{digits}g}"


def _pct(e: Estimate) -> str:
    rel = e.relative_std
    return "" if rel is None else f" ({100 * rel:.2g}%)"


def _fit_summary(fit: LinearFit, unit: str) -> str:
    corr = fit.strongest_correlation
    c = "" if corr is None else f"; strongest correlation {corr[0]} ~ {corr[1]} {corr[2]:+.3f}"
    return (
        f"residual RMS {_g(fit.rms)} {unit}, R^2 {_g(fit.r_squared, 5)}, "
        f"{int(fit.used.sum())} samples used, {fit.outliers} left out as outliers (> 5 sigma); "
        f"condition number of the scaled design {_g(fit.condition_number, 3)}{c}"
    )


def report_lines(result: CalibrationResult) -> list[str]:
    m = result.motor
    pts = m.points
    kT = m.torque_constant_n_m_a
    where = ", ".join(Path(s).name for s in result.sources)
    window = ""
    if result.window_s is not None:
        window = f" (fitted on {result.window_s[0]:.1f}-{result.window_s[1]:.1f} s only)"
    truth = "ESC currents" if result.truth == "esc" else "battery current"
    out = [
        f"calibration of {where}{window}: {result.rotor_data_s:.1f} s of rotor data, "
        f"fitted to the {truth} (--truth {result.truth}; {result.truth_reason})",
    ]
    out += result.warnings
    if result.agreement is not None:
        out.append(result.agreement.sentence(result.truth))
    out.append(
        "motor current, eq. current: i = (T_f + kappa_0 v^2 + D_f v + J dv/dt) / kappa_T"
        + (
            " per ESC sample"
            if result.truth == "esc"
            else ", summed over the spinning rotors at each battery sample, plus the avionics "
            "current (i_bat = sum i_r + I_avionics, the paper's accounting with what the rest "
            "of the vehicle draws)"
        )
    )
    if pts.left_out:
        out.append(
            "  left out before fitting: " + "; ".join(f"{n} {why}" for why, n in pts.left_out)
        )
    out.append("  " + _fit_summary(m.current, "A"))
    for e in m.current.estimates:
        value, std, ok = m.physical(e.name)
        if ok:
            out.append(
                f"  {e.label:<16} = {_g(e.value)} +- {_g(e.std, 2)} {e.unit}{_pct(e)}"
                f"  ->  {e.name} = {_g(value)} +- {_g(std, 2)}"
            )
        else:
            out.append(
                f"  {e.label:<16} not identifiable from this log ({e.reason}): {e.name} kept at "
                f"{_g(value)} (base)"
            )
    off = m.offset
    if off.estimate is None:
        out.append(
            f"  avionics current {off.note}: kept at {_g(result.vehicle.avionics.current_a)} A "
            "(base)"
        )
    elif off.identified:
        e = off.estimate
        out.append(
            f"  {e.label:<16} = {_g(e.value)} +- {_g(e.std, 2)} A{_pct(e)}  ->  avionics "
            f"current_a, from {off.note}"
        )
    else:
        out.append(f"  {off.estimate.label:<16} from {off.note}")
    out.append("  " + describe_torque_constant(m))
    el = m.electrical
    if el.fit is None:
        out.append(
            f"R, kappa_E: not identifiable from this log: {el.note}; kept at R "
            f"{_g(m.motor.resistance_ohm)} ohm, kappa_E {_g(m.motor.back_emf_constant_v_s_rad)} V.s/rad"
        )
    else:
        out.append(f"R, kappa_E from the {el.source}: {el.note}")
        unit = "V" if el.source == "terminal voltage" else "W"
        out.append("  " + _fit_summary(el.fit, unit))
        for e in el.fit.estimates:
            if e.identified:
                out.append(f"  {e.label:<16} = {_g(e.value)} +- {_g(e.std, 2)} {e.unit}{_pct(e)}")
            else:
                out.append(
                    f"  {e.label:<16} not identifiable from this log ({e.reason}): kept at "
                    f"{_g(e.value)} {e.unit} (base)"
                )
        if el.identified("back_emf_constant_v_s_rad"):
            out.append(
                f"  (an ideal DC motor has kappa_T = kappa_E in SI; kappa_T stays {_g(kT)} "
                "unless the base profile says otherwise)"
            )
    p = result.pack
    out.append("pack:")
    r = p.estimate("internal_resistance_ohm")
    if r is not None and r.identified:
        out.append(
            f"  internal resistance R_int = {_g(r.value)} +- {_g(r.std, 2)} ohm{_pct(r)}: "
            f"{p.internal_resistance_note}"
        )
    else:
        out.append(
            f"  internal resistance: {p.internal_resistance_note}; kept at "
            f"{_g(p.battery.internal_resistance_ohm)} ohm"
        )
    c = p.estimate("capacity_as")
    if c is not None and c.identified:
        out.append(
            f"  capacity B = {c.value:.0f} +- {c.std or 0:.0f} As{_pct(c)}: {p.capacity_note}"
        )
    else:
        out.append(
            f"  capacity: {p.capacity_note}; {p.battery.capacity_as:.0f} As from {p.capacity_source}"
        )
    out.append(f"  {p.kibam_note}")
    out.append(f"  {p.nominal_voltage_note}")
    out.append(f"  {result.pack_count_note}")
    for check in (result.power_check, result.fitted_power_check):
        if check is not None and check.plausible:  # the implausible ones lead the report
            out.append(check.sentence())
    out.append(
        "not calibrated (kept from the base profile): the airframe (mass, inertia, lift "
        "coefficient, v_max), communication and DLC parameters"
    )
    return out


def _estimate_dict(e: Estimate) -> dict[str, Any]:
    return {
        "name": e.name,
        "label": e.label,
        "unit": e.unit,
        "value": e.value,
        "std": e.std,
        "identified": e.identified,
        "base": e.base,
        "reason": e.reason or None,
    }


def _fit_dict(fit: LinearFit | None) -> dict[str, Any] | None:
    if fit is None:
        return None
    corr = fit.strongest_correlation
    return {
        "estimates": [_estimate_dict(e) for e in fit.estimates],
        "residual_rms": fit.rms,
        "r_squared": fit.r_squared,
        "samples_used": int(fit.used.sum()),
        "outliers": fit.outliers,
        "condition_number": fit.condition_number,
        "strongest_correlation": None
        if corr is None
        else {"a": corr[0], "b": corr[1], "coefficient": corr[2]},
    }


def report_dict(result: CalibrationResult) -> dict[str, Any]:
    m, p = result.motor, result.pack
    motor_fields = {}
    for name in (*MOTOR_FIELDS, "resistance_ohm", "back_emf_constant_v_s_rad"):
        value, std, ok = m.physical(name)
        motor_fields[name] = {"value": value, "std": std, "identified": ok}
    motor_fields["torque_constant_n_m_a"] = {
        "value": m.torque_constant_n_m_a,
        "std": None,
        "identified": False,
    }
    a = result.agreement
    return {
        "sources": list(result.sources),
        "window_s": None if result.window_s is None else list(result.window_s),
        "truth": result.truth,
        "truth_requested": result.truth_requested,
        "truth_reason": result.truth_reason,
        "warnings": result.warnings,
        "power_check": None if result.power_check is None else check_dict(result.power_check),
        "fitted_power_check": None
        if result.fitted_power_check is None
        else check_dict(result.fitted_power_check),
        "range_checks": [
            {"name": c.name, "value": c.value, "limit": c.limit, "ok": c.ok, "message": c.message}
            for c in result.range_checks
        ],
        "rotor_data_s": result.rotor_data_s,
        "esc_battery_agreement": None
        if a is None
        else {
            "samples": a.samples,
            "esc_sum_mean_a": a.esc_sum_mean_a,
            "battery_mean_a": a.battery_mean_a,
            "ratio": a.ratio,
            "offset_a": a.offset_a,
            "slope": a.slope,
            "r_squared": a.r_squared,
            "disagree": a.disagree,
            "sentence": a.sentence(result.truth),
        },
        "esc_voltage": {"kind": result.voltage_role.kind, "detail": result.voltage_role.detail},
        "current_fit": {
            **(_fit_dict(m.current) or {}),
            "left_out": dict(m.points.left_out),
        },
        "load_offset": {
            "source": m.offset.source,
            "note": m.offset.note,
            "estimate": None if m.offset.estimate is None else _estimate_dict(m.offset.estimate),
            "avionics_current_a": result.vehicle.avionics.current_a,
        },
        "torque_constant_note": describe_torque_constant(m),
        "electrical_fit": {
            "source": m.electrical.source,
            "note": m.electrical.note,
            "fit": _fit_dict(m.electrical.fit),
        },
        "motor": motor_fields,
        "pack": {
            "internal_resistance": _fit_dict(p.internal_resistance),
            "internal_resistance_note": p.internal_resistance_note,
            "capacity": _fit_dict(p.capacity),
            "capacity_note": p.capacity_note,
            "capacity_as": p.battery.capacity_as,
            "capacity_source": p.capacity_source,
            "used_charge_as": p.used_charge_as,
            "used_fraction": p.used_fraction,
            "kibam_note": p.kibam_note,
            "nominal_voltage_v": p.battery.nominal_voltage_v,
            "nominal_voltage_note": p.nominal_voltage_note,
            "pack_count": result.vehicle.pack_count,
        },
        "profile_name": result.vehicle.name,
    }
