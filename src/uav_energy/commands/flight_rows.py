"""The replay summary's rows for the flight's figures and the vehicle's identity (issue 18):
one 'label  value' per row, every n/a with its reason; the per-phase table for a log that
ends landed and disarmed."""

from __future__ import annotations

from typing import Any

from uav_energy.estimator.phases import PHASES

IDENTITY_ROWS = (
    ("system_id", "vehicle system id"),
    ("autopilot_uid", "autopilot uid"),
    ("board", "board"),
    ("serial", "serial"),
    ("firmware", "firmware"),
)
DESCRIPTION_ROWS = (
    ("cell_count", "pack cells"),
    ("pole_pairs", "motor pole pairs"),
    ("motor_count", "motors"),
)


def _na(why: str | None) -> str:
    return f"n/a: {why}" if why else "n/a: not known"


def _num(v: float | None, unit: str, digits: int, why: str | None) -> str:
    return _na(why) if v is None else f"{v:.{digits}f} {unit}"


def _pair(measured: float | None, model: float | None, fmt: str, na: str) -> str:
    """``measured / model`` for the table: a missing figure is ``n/a: ...``."""
    a = na if measured is None else fmt.format(measured)
    b = "n/a: no model current" if model is None else fmt.format(model)
    return f"{a} / {b}"


def identity_rows(s: Any) -> list[tuple[str, str]]:
    """The vehicle's identity and description, each with its origin."""
    v = s.vehicle or {}
    na = s.not_available
    rows = []
    for key, label in IDENTITY_ROWS:
        value = v.get(key)
        rows.append((label, _na(na.get(f"vehicle.{key}")) if value is None else str(value)))
    if v.get("name"):
        rows.append(("craft name", str(v["name"])))
    for key, label in DESCRIPTION_ROWS:
        fig = v.get(key)
        if fig:
            rows.append((label, f"{fig['value']} ({fig['origin']})"))
    return rows


def flight_rows(s: Any) -> list[tuple[str, str]]:
    """When, how long airborne and how far, the energy and charge (measured and model), and
    the per-phase table for a log that ends landed and disarmed."""
    na = s.not_available
    rows = [
        ("start time (UTC)", s.start_time_utc or _na(na.get("start_time_utc"))),
        (
            "airborne",
            _num(s.airborne_s, "s", 1, "not tallied")
            + ("" if s.distance_m is None else f", {s.distance_m:.0f} m horizontally"),
        ),
        (
            "airborne energy, measured / model",
            _num(None if s.energy_j is None else s.energy_j / 1000, "kJ", 2, na.get("energy_j"))
            + " / "
            + _num(
                None if s.model_energy_j is None else s.model_energy_j / 1000,
                "kJ",
                2,
                na.get("model_energy_j"),
            ),
        ),
        (
            "airborne charge, measured / model",
            _num(s.charge_as, "As", 0, na.get("charge_as"))
            + " / "
            + _num(s.model_charge_as, "As", 0, na.get("model_charge_as")),
        ),
    ]
    if s.phases is None:
        rows.append(("per phase", _na(na.get("phases"))))
    elif not s.ended_landed:
        rows.append(
            (
                "per phase",
                "in --json only: the log does not end landed and disarmed (the table is "
                "shown for a whole flight)",
            )
        )
    else:
        rows.append(
            (
                "per phase",
                "time, energy measured / model (kJ), charge measured / model (As), mean "
                "current, mean power",
            )
        )
        for name in PHASES:
            p = s.phases[name]
            if p["time_s"] <= 0:
                rows.append((f"phase {name}", "0.0 s: none in this flight"))
                continue
            missing = "n/a: no battery report"
            rows.append(
                (
                    f"phase {name}",
                    f"{p['time_s']:.1f} s, "
                    + _pair(
                        None if p["energy_j"] is None else p["energy_j"] / 1000,
                        None if p["model_energy_j"] is None else p["model_energy_j"] / 1000,
                        "{:.2f}",
                        missing,
                    )
                    + " kJ, "
                    + _pair(p["charge_as"], p["model_charge_as"], "{:.0f}", missing)
                    + " As, "
                    + ("-" if p["mean_current_a"] is None else f"{p['mean_current_a']:.1f} A")
                    + ", "
                    + ("-" if p["mean_power_w"] is None else f"{p['mean_power_w']:.0f} W"),
                )
            )
    return rows
