"""`uav-energy paper`: Section V as a readable side-by-side report, or as JSON."""

from __future__ import annotations

from typing import Any

from uav_energy.model.motor import VARIANTS, Variant
from uav_energy.model.params import VehicleParams
from uav_energy.paper.claims import check_claims
from uav_energy.paper.experiment import PaperResult, run_experiment


def paper_json(vehicle: VehicleParams, variant: Variant) -> dict[str, Any]:
    """The chosen variant's numbers at top level, the other variant under ``other_variant``."""
    other: Variant = "as_printed" if variant == "corrected" else "corrected"
    out = run_experiment(vehicle, variant=variant).to_json()
    out["vehicle"] = vehicle.name
    out["other_variant"] = run_experiment(vehicle, variant=other).to_json()
    out["claims_checked_with"] = "corrected"
    out["claims"] = [
        {
            "figure": c.figure,
            "claim": c.text,
            "confirmed": bool(c.confirmed),
            "evidence": c.evidence,
        }
        for c in check_claims(vehicle, variant="corrected")
    ]
    return out


def _rows(r: PaperResult) -> list[tuple[str, float, str]]:
    rows: list[tuple[str, float, str]] = []
    rows += [(k, v, "") for k, v in r.coefficients.as_dict().items()]
    rows.append(("v_h (hover rotor speed)", r.hover_rotor_speed_rad_s, "rad/s"))
    rows.append(("F (max thrust)", r.max_thrust_n, "N"))
    p = r.plan
    rows.append(("A2 (accelerating force)", float(p.accel_force_n), "N"))
    rows.append(("A4 (braking force)", float(p.brake_force_n), "N"))
    rows.append(("d2 / d4", float(p.accel_distance_m), "m"))
    rows.append(("", float(p.brake_distance_m), "m"))
    rows += [(f"tau_{j + 1}", t, "s") for j, t in enumerate(r.switching_times_s)]
    rows += [(f"E_{s + 1}", e, "J") for s, e in enumerate(r.stage_energies_j)]
    rows.append(("E_trav", float(p.travel_energy_j), "J"))
    rows.append(("E_hov (20 s)", r.hover_energy_j, "J"))
    rows.append(("E_comm", r.comm_energy_j, "J"))
    rows.append(("E_harv", r.harvested_energy_j, "J"))
    rows.append(("i_dis while hovering", r.discharge_current_hover_a, "A"))
    rows.append(("i_ch from DLC", r.charge_current_a, "A"))
    for size, g in r.gamma.items():
        rows.append((f"gamma B={size} travel", g["travel"], ""))
        rows.append((f"gamma B={size} hover+comm", g["hover_comm"], ""))
        rows.append((f"gamma B={size} without WPT", g["total_without_wpt"], ""))
        rows.append((f"gamma B={size} with WPT", g["with_wpt"], ""))
    return rows


def paper_text(vehicle: VehicleParams, variant: Variant) -> str:
    results = {v: run_experiment(vehicle, variant=v) for v in VARIANTS}
    order = [variant] + [v for v in VARIANTS if v != variant]
    main, other = (_rows(results[v]) for v in order)
    lines = [
        f"Section V experiment, vehicle {vehicle.name}: w_I={results[variant].plan.start_m.tolist()} m"
        f" -> w_D={results[variant].plan.end_m.tolist()} m",
        f"{'quantity':<28} {order[0]:>18} {order[1]:>18}  unit",
        "-" * 72,
    ]
    for (name, a, unit), (_, b, _) in zip(main, other, strict=True):
        lines.append(f"{name:<28} {a:>18.10g} {b:>18.10g}  {unit}")
    r = results[variant]
    lines += [
        "",
        f"DLC: source {r.dlc_distance_m:.1f} m away, nu = {r.dlc_efficiency:.6f}, "
        f"P_s = {r.dlc_source_power_w:.2f} W (eq. DLC2 bound {r.dlc_source_power_bound_w:.2f} W), "
        f"P0 = {r.harvested_power_w:.2f} W",
        "",
        "Claims of Section V, checked with the corrected model:",
    ]
    for c in check_claims(vehicle, variant="corrected"):
        mark = "confirmed    " if c.confirmed else "NOT confirmed"
        lines.append(f"  Fig. {c.figure} {mark} {c.text}")
        lines.append(f"       {c.evidence}")
    return "\n".join(lines)
