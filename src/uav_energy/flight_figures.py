"""The replay summary's flight figures (issue 18's per-phase energy, issue 20's row keys):
what :class:`~uav_energy.sinks.phase_tally.PhaseTally` found, with the vehicle's identity and
the log's start time (:mod:`uav_energy.log_identity`), put into a
:class:`~uav_energy.pipeline.RunSummary`, and why each figure that is None is not there.

Keys (``replay --json``): ``phases`` = {hover|cruise|climb|descent: {time_s, energy_j,
charge_as, mean_current_a, mean_power_w, model_energy_j, model_charge_as}}; ``airborne_s``,
``distance_m``, ``energy_j``, ``charge_as`` (measured), ``model_energy_j``,
``model_charge_as``; ``start_time_utc``; ``vehicle``.
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

from uav_energy.estimator import load_source
from uav_energy.estimator import phases as phase_tally
from uav_energy.estimator.phases import FlightTally
from uav_energy.log_identity import recorded_autopilot_version, start_time_utc, vehicle_identity
from uav_energy.model.voltage import cell_count

if TYPE_CHECKING:
    from uav_energy.estimator.monitor import EnergyMonitor
    from uav_energy.sinks.phase_tally import PhaseTally
    from uav_energy.sources.replay import ReplaySource

NO_BATTERY = (
    "the log has no battery report with a current (and a voltage, for the energy) while "
    "airborne (BATTERY_STATUS, SYS_STATUS; DataFlash BAT/CURR, ULog battery_status)"
)
RULES = {
    "hover": (
        f"|v_h| < {phase_tally.HOVER_HORIZONTAL_M_S:g} m/s and |v_z| < "
        f"{phase_tally.HOVER_VERTICAL_M_S:g} m/s"
    ),
    "cruise": f"|v_h| >= {phase_tally.HOVER_HORIZONTAL_M_S:g} m/s, level within "
    f"+-{phase_tally.CLIMB_M_S:g} m/s",
    "climb": f"v_z >= {phase_tally.CLIMB_M_S:g} m/s",
    "descent": f"v_z <= -{phase_tally.CLIMB_M_S:g} m/s",
}
"""Each phase's rule, as the summary and the docs state it."""


def fill(
    summary: Any,
    tally: PhaseTally,
    mon: EnergyMonitor,
    mcap_path: Path,
    src: ReplaySource,
    topics: list[str],
) -> None:
    """The flight's figures, the vehicle's identity and the log's start time, into a
    finished replay's ``summary``."""
    found = tally.result()
    battery = mon.vehicle.battery
    vehicle, reasons = vehicle_identity(
        src.summary.metadata,
        recorded_autopilot_version(mcap_path, set(topics)),
        found,
        profile_cells=cell_count(battery),
        profile_voltage_v=battery.nominal_voltage_v,
        pole_pairs_setting=mon.config.pole_pairs,
    )
    imported = "import_format" in src.summary.metadata
    start = start_time_utc(mcap_path, src.summary.start_log_time_ns, imported)
    apply(summary, found, vehicle, reasons, start)


def apply(
    summary: Any,
    tally: FlightTally,
    vehicle: dict[str, Any],
    vehicle_reasons: dict[str, str],
    start: tuple[str | None, str],
) -> None:
    """Fill ``summary``'s flight figures and add their reasons to its ``not_available``."""
    na: dict[str, str] = {}
    no_model = summary.load_source == load_source.NONE
    summary.start_time_utc, summary.start_time_from = start
    if start[0] is None:
        na["start_time_utc"] = start[1]
    summary.airborne_s = tally.airborne_s
    summary.airborne_from = tally.airborne_from
    summary.ended_landed = tally.ended_landed
    summary.distance_m = tally.distance_m
    summary.energy_j, summary.charge_as = tally.energy_j, tally.charge_as
    summary.model_energy_j = None if no_model else tally.model_energy_j
    summary.model_charge_as = None if no_model else tally.model_charge_as
    not_airborne = (
        "the vehicle was not airborne in the replayed log (" + tally.airborne_from + ")"
        if tally.airborne_s <= 0
        else None
    )
    why_load = load_source.WHY[load_source.NONE]
    if tally.distance_m is None:
        na["distance_m"] = tally.why_no_phases
    for key in ("energy_j", "charge_as"):
        if getattr(summary, key) is None:
            na[key] = not_airborne or NO_BATTERY
    for key in ("model_energy_j", "model_charge_as"):
        if getattr(summary, key) is None:
            na[key] = why_load
    if tally.phases is None:
        summary.phases = None
        na["phases"] = tally.why_no_phases
    else:
        summary.phases = {}
        for name, figures in tally.phases.items():
            row = asdict(figures)
            if no_model:
                row["model_energy_j"] = row["model_charge_as"] = None
            summary.phases[name] = row
            for key, value in row.items():
                if value is not None:
                    continue
                if figures.time_s <= 0:
                    why = f"no {name} in this flight (never {RULES[name]} while airborne)"
                elif key.startswith("model_"):
                    why = why_load
                else:
                    why = NO_BATTERY
                na[f"phases.{name}.{key}"] = why
    summary.vehicle = vehicle
    na.update(vehicle_reasons)
    summary.not_available.update(na)
