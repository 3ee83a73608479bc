"""The row contract of ``batch`` (writes) and the fleet report (reads): one row per log.

:class:`FlightRow` is the row in Python; :func:`arrow_schema` the same columns as a pyarrow
schema (Parquet). Names carry their units, SI throughout; ``None`` (null) means not known,
and the row's ``not_available`` (a JSON object) says why for each figure left null. Columns
may be added; none is ever renamed.

The vehicle's identity (``vehicle_id``) is the best the log offers, in this order: the
autopilot's unique id (``autopilot_uid``), else the flight controller's ``serial``, else
``board`` and system id as ``"<board>-sys<N>"``, else ``"sys<N>"``, else ``"unknown"``.

pyarrow is imported only by :func:`arrow_schema` (the optional extra ``fleet``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from datetime import datetime
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pyarrow as pa

PHASES = ("hover", "cruise", "climb", "descent")
STATUSES = ("ok", "error")
LOG_KINDS = ("mcap", "ulog", "dataflash", "tlog", "betaflight", "unknown")
TIMING_COLUMNS = ("run_id", "processed_at", "task_wall_s", "worker")
"""Columns that say when, where and by which run a row was made: two runs of the same logs
give the same rows but these."""


@dataclass(frozen=True)
class FlightRow:
    """One log, as ``batch`` found it (see the module for the conventions)."""

    source: str
    """The log's absolute path (as given, or as found in a folder or through a glob, made
    absolute; symlinks not followed)."""
    sha256: str | None
    """Hex digest of the file's bytes (None only when the file could not be read)."""
    log_kind: str
    """mcap, ulog, dataflash, tlog, betaflight; unknown for a file that is none of them."""
    status: str
    """``"ok"``, or ``"error"``: ``error`` says why (the figures are then null)."""
    error: str | None = None
    """The one-line message the command line would print for this log."""
    warnings: str | None = None
    """What the import warned of or found damaged ("; " between them); the row is still ok."""
    uav_energy_version: str = ""
    # vehicle identity
    system_id: int | None = None
    autopilot_uid: str | None = None
    board: str | None = None
    serial: str | None = None
    vehicle_id: str = "unknown"
    # the flight
    start_time: datetime | None = None
    """The log's own clock (GPS / system time) at its first message, UTC."""
    duration_s: float | None = None
    airborne_s: float | None = None
    distance_m: float | None = None
    energy_j: float | None = None
    """Measured while airborne (the packs' current x voltage): the figure the phases split."""
    charge_as: float | None = None
    """Measured while airborne, as ``energy_j``."""
    model_energy_j: float | None = None
    """The monitor's model of ``energy_j`` (the same airborne time)."""
    model_charge_as: float | None = None
    consumed_model_as: float | None = None
    """The whole log's charge by the monitor's model (the replay's "charge used (model)")."""
    consumed_measured_as: float | None = None
    """The whole log's by the vehicle's coulomb counter (the flying pack's: docs/fleet.md)."""
    hover_time_s: float | None = None
    hover_energy_j: float | None = None
    hover_charge_as: float | None = None
    cruise_time_s: float | None = None
    cruise_energy_j: float | None = None
    cruise_charge_as: float | None = None
    climb_time_s: float | None = None
    climb_energy_j: float | None = None
    climb_charge_as: float | None = None
    descent_time_s: float | None = None
    descent_energy_j: float | None = None
    descent_charge_as: float | None = None
    hover_current_a: float | None = None
    """Mean battery current over the hover phase."""
    hover_power_w: float | None = None
    """Mean electrical power over the hover phase."""
    # model against measurements
    load_source: str | None = None
    """Where the monitor's load came from (esc rpm, motor commands, thrust, current only)."""
    current_error_mean_a: float | None = None
    """Mean of model - measured battery current."""
    consumed_error_as: float | None = None
    """Model - measured charge at the end of the log."""
    # the pack
    capacity_as: float | None = None
    capacity_std_as: float | None = None
    internal_resistance_ohm: float | None = None
    internal_resistance_std_ohm: float | None = None
    capacity_note: str | None = None
    """How the capacity was found, or why it was not (the estimator's own words)."""
    internal_resistance_note: str | None = None
    pack_from: str | None = None
    """Which estimator gave the pack columns: "pack health" (uav_energy.fleet.pack_health,
    the default) or "calibration" (``--calibrate``)."""
    drawable_charge_as: float | None = None
    """What the monitor learnt of the charge one pack can give (its available well)."""
    drawable_charge_std_as: float | None = None
    # against the truth (simulator logs)
    prediction_error_pct: float | None = None
    """Worst |predicted - true flight time| / true, in %, from 20% of the flight on."""
    truth_empty_time_s: float | None = None
    truth_vehicle: str | None = None
    """The name of the vehicle the simulator flew (its /truth/summary)."""
    truth_capacity_as: float | None = None
    truth_internal_resistance_ohm: float | None = None
    # how the row was made
    profile: str | None = None
    """The vehicle profile the monitor started from (its name)."""
    calibrated: bool = False
    """``--calibrate``: the pack columns come from a per-log calibration."""
    not_available: str = "{}"
    """JSON: each figure left null, and why."""
    run_id: str = ""
    processed_at: datetime | None = None
    task_wall_s: float | None = None
    worker: str | None = None

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


COLUMNS: tuple[str, ...] = tuple(f.name for f in fields(FlightRow))


def arrow_schema() -> pa.Schema:
    """The columns of :class:`FlightRow` as a pyarrow schema (timestamps in us, UTC)."""
    import pyarrow as pa

    types = {
        "system_id": pa.int64(),
        "start_time": pa.timestamp("us", tz="UTC"),
        "processed_at": pa.timestamp("us", tz="UTC"),
        "calibrated": pa.bool_(),
    }
    out = []
    for f in fields(FlightRow):
        kind = types.get(f.name)
        if kind is None:
            kind = pa.string() if f.type in ("str", "str | None") else pa.float64()
        nullable = f.name not in ("source", "log_kind", "status", "vehicle_id", "run_id")
        out.append(pa.field(f.name, kind, nullable=nullable))
    return pa.schema(out)


def vehicle_id(
    system_id: int | None, autopilot_uid: str | None, board: str | None, serial: str | None
) -> str:
    """The best identity the log gives (the order in the module docstring)."""
    if autopilot_uid:
        return autopilot_uid
    if serial:
        return serial
    if board:
        return board if system_id is None else f"{board}-sys{system_id}"
    return "unknown" if system_id is None else f"sys{system_id}"
