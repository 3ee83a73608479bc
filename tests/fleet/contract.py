"""The row contract of a flights table (issue 20), as the tests write it: one row per log,
the names and units ``uav-energy batch`` writes (``uav_energy.fleet.schema``, being written
alongside; until it lands the tests build the rows themselves from the replay summary and
the pack health, which is what its task does).

Per-phase figures: the replay summary's ``phases`` where it has them; until then the hover
figures are taken here from the log as that summary defines them (hover: horizontal speed
< 1 m/s and vertical speed < 0.5 m/s from LOCAL_POSITION_NED; energy from the measured
battery voltage x current)."""

from __future__ import annotations

import hashlib
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from uav_energy import __version__
from uav_energy.calibration.dataset import load_flight
from uav_energy.estimator.config import MonitorConfig
from uav_energy.fleet.pack_health import pack_health_of
from uav_energy.logfile.reader import LogReader
from uav_energy.pipeline import replay_log

FLOAT = pa.float64()
PHASES = ("hover", "cruise", "climb", "descent")
SCHEMA = pa.schema(
    [
        ("source", pa.string()),
        ("sha256", pa.string()),
        ("log_kind", pa.string()),
        ("status", pa.string()),
        ("error", pa.string()),
        ("uav_energy_version", pa.string()),
        ("system_id", pa.int64()),
        ("autopilot_uid", pa.string()),
        ("board", pa.string()),
        ("serial", pa.string()),
        ("vehicle_id", pa.string()),
        ("start_time", pa.timestamp("us", tz="UTC")),
        *[(k, FLOAT) for k in ("duration_s", "airborne_s", "distance_m", "energy_j", "charge_as")],
        *[(f"{p}_{k}", FLOAT) for p in PHASES for k in ("time_s", "energy_j", "charge_as")],
        ("hover_current_a", FLOAT),
        ("hover_power_w", FLOAT),
        ("load_source", pa.string()),
        ("current_error_mean_a", FLOAT),
        ("consumed_error_as", FLOAT),
        ("capacity_as", FLOAT),
        ("capacity_std_as", FLOAT),
        ("internal_resistance_ohm", FLOAT),
        ("internal_resistance_std_ohm", FLOAT),
        ("prediction_error_pct", FLOAT),
        ("internal_resistance_note", pa.string()),
        ("capacity_note", pa.string()),
    ]
)

HOVER_SPEED_M_S = 1.0
HOVER_CLIMB_M_S = 0.5


def hover_from_log(mcap: Path, t_s, v, i, t0_ns: int) -> dict[str, float]:
    """Hover time, energy, charge, mean current and power from the log (module docstring)."""
    with LogReader(mcap) as r:
        pos = [(t, d) for _, t, d in r.json_messages("/mavlink/LOCAL_POSITION_NED")]
    tp = np.array([(t - t0_ns) / 1e9 for t, _ in pos])
    vh = np.array([np.hypot(d["vx"], d["vy"]) for _, d in pos])
    vz = np.array([abs(d["vz"]) for _, d in pos])
    j = np.clip(np.searchsorted(tp, t_s, side="right") - 1, 0, len(tp) - 1)
    hover = (vh[j] < HOVER_SPEED_M_S) & (vz[j] < HOVER_CLIMB_M_S)
    dt = np.diff(t_s, append=t_s[-1])
    time_s = float(np.sum(dt[hover]))
    energy = float(np.sum((v * i * dt)[hover]))
    charge = float(np.sum((i * dt)[hover]))
    return {
        "hover_time_s": time_s,
        "hover_energy_j": energy,
        "hover_charge_as": charge,
        "hover_current_a": charge / time_s,
        "hover_power_w": energy / time_s,
    }


def _start_time(mcap: Path) -> datetime | None:
    with LogReader(mcap) as r:
        for _, _, d in r.json_messages("/mavlink/SYSTEM_TIME"):
            if d.get("time_unix_usec"):
                return datetime.fromtimestamp(d["time_unix_usec"] / 1e6, tz=UTC)
    return None


def flight_row(mcap: Path, config: MonitorConfig | None = None) -> dict[str, Any]:
    """The contract's row for one simulated log: replay summary + pack health."""
    config = config or MonitorConfig()
    summary = replay_log(mcap, config)
    flight = load_flight(mcap, pole_pairs=config.pole_pairs)
    health = pack_health_of(flight, config.vehicle.battery)
    row: dict[str, Any] = dict.fromkeys(SCHEMA.names)
    vehicle = getattr(summary, "vehicle", None) or {}
    sysid = vehicle.get("system_id")
    if sysid is None:
        with LogReader(mcap) as r:
            sysid = next(d["_sysid"] for _, _, d in r.json_messages("/mavlink/HEARTBEAT"))
    phases = getattr(summary, "phases", None)
    if phases:
        for p in PHASES:
            ph = phases.get(p) or {}
            row[f"{p}_time_s"] = ph.get("time_s")
            row[f"{p}_energy_j"] = ph.get("energy_j")
            row[f"{p}_charge_as"] = ph.get("charge_as")
        hov = phases.get("hover") or {}
        row["hover_current_a"] = hov.get("mean_current_a")
        row["hover_power_w"] = hov.get("mean_power_w")
    else:
        b = flight.battery
        assert b is not None
        row.update(hover_from_log(mcap, b.time_s, b.voltage_v, b.current_a, flight.start_ns))
    row.update(
        source=str(mcap),
        sha256=hashlib.sha256(mcap.read_bytes()).hexdigest(),
        log_kind="mcap",
        status="ok",
        uav_energy_version=__version__,
        system_id=sysid,
        vehicle_id=f"sys{sysid}",
        start_time=_start_time(mcap),
        duration_s=summary.log_duration_s,
        charge_as=summary.consumed_measured_as,
        load_source=summary.load_source,
        current_error_mean_a=summary.current_error_mean_a,
        consumed_error_as=summary.consumed_error_as,
        prediction_error_pct=summary.max_abs_error_pct_after_20pct,
        internal_resistance_ohm=health.internal_resistance_ohm,
        internal_resistance_std_ohm=health.internal_resistance_std_ohm,
        capacity_as=health.capacity_as,
        capacity_std_as=health.capacity_std_as,
        internal_resistance_note=health.notes[0],
        capacity_note=health.notes[1],
    )
    return row


def error_row(source: str, message: str) -> dict[str, Any]:
    row: dict[str, Any] = dict.fromkeys(SCHEMA.names)
    row.update(source=source, status="error", error=message, uav_energy_version=__version__)
    return row


def write_table(
    rows: list[dict[str, Any]], path: Path, extra: dict[str, str] | None = None
) -> Path:
    """The rows as Parquet in the contract's schema (plus ``extra`` string columns)."""
    schema = SCHEMA
    for name in extra or {}:
        schema = schema.append(pa.field(name, pa.string()))
    pq.write_table(pa.Table.from_pylist(rows, schema=schema), path)
    return path
