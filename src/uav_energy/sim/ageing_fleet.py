"""An ageing fleet: several simulated vehicles, each flying flights in time order while its
pack wears (the internal resistance rising, the capacity falling, flight by flight), one
flight of one vehicle drawing more than its history (a damaged motor): what the fleet
report (:mod:`uav_energy.fleet.report`) is tested on.

Each flight is the synthetic vehicle (:class:`~uav_energy.sim.vehicle.SyntheticVehicle`)
flying :data:`HOP` for ``duration_s`` with its own profile (the base with that flight's
``battery.internal_resistance_ohm`` and ``battery.capacity_as``: what ``sim --profile``
would fly; :func:`uav_energy.profile_file.dumps_profile` writes it), recorded in the
project's MCAP format at ``--speed 0`` with a start time of its own, so the logs sort in
time order. The packs start full (a fresh charge each flight).

Seeded draws (``numpy.random.default_rng(seed)``), per vehicle: its first flight's R_int
(``R0_OHM``), its rise per flight (``R_RISE_OHM``), its first capacity (``C0_FRACTION`` of
the base's) and its fade per flight (``C_FADE``, a fraction of its first capacity); per
flight, the days since the last (``DAYS_BETWEEN``) and a small scatter about the line
(``R_SCATTER``, ``C_SCATTER``: no two packs age exactly alike). The truth (each flight's
R_int and capacity; each vehicle's line, and the slope of its flights' values about it,
``flights_*_slope``: with the scatter, what a report of those flights can see at best) is
what :func:`make_fleet` writes beside the logs as ``fleet_truth.json``. The outlier flight's motors have ``OUTLIER_DAMPING`` x the
viscous damping D_f (a worn bearing): ~11% more hover current with the same pack.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from uav_energy.logfile.writer import LogWriter
from uav_energy.missions.geo import GeoOrigin
from uav_energy.missions.mission import Mission, Waypoint
from uav_energy.model.params import PHANTOM2_E300, VehicleParams, to_profile_dict
from uav_energy.outputs import PendingFile, check_outputs, write_text
from uav_energy.sim.flight import SimOptions
from uav_energy.sim.vehicle import SyntheticVehicle, VehicleConfig

START_UNIX_S = 1_800_000_000.0
"""2027-01-15T08:00:00Z, the bundled replay logs' start."""
DISCARD = "udpout:127.0.0.1:9"
DAY_S = 86_400.0
FIRST_SYSTEM_ID = 11

R0_OHM = (0.015, 0.025)
R_RISE_OHM = (0.0006, 0.0015)
C0_FRACTION = (0.95, 1.0)
C_FADE = (0.003, 0.008)
DAYS_BETWEEN = (0.5, 2.5)
R_SCATTER = 0.01
C_SCATTER = 0.002
OUTLIER_DAMPING = 1.15
TRUTH_RATE_HZ = 1.0
"""/truth/state once a second (the truth that matters here is per flight, in
``fleet_truth.json``): a tenth of the default's cost of recording."""

HOP = Mission(
    name="fleet-hop",
    origin=GeoOrigin(45.3876, -75.6960, 70.0),
    start_m=(0.0, 0.0, 30.0),
    waypoints=(
        Waypoint((120.0, 0.0, 30.0), hold_s=15.0),
        Waypoint((120.0, 120.0, 40.0), hold_s=15.0),
        Waypoint((0.0, 0.0, 30.0), hold_s=20.0),
    ),
)
"""Three legs of 120-170 m with holds of 15-20 s between them (about 80 s), then a hover
over home: current steps at every leg, and whole-percent steps of the pack's remaining %."""


@dataclass(frozen=True)
class AgeingSpec:
    vehicles: int = 3
    flights: int = 10
    duration_s: float = 90.0
    seed: int = 0
    outlier: tuple[int, int] | None = (1, 6)
    """(vehicle, flight), both from 0: the flight with the damaged motor; None = none."""


@dataclass(frozen=True)
class VehicleAgeing:
    """The trend a vehicle was given: the line its flights scatter about."""

    vehicle: int
    system_id: int
    r0_ohm: float
    r_slope_ohm_per_flight: float
    c0_as: float
    c_slope_as_per_flight: float


@dataclass(frozen=True)
class FlightTruth:
    vehicle: int
    system_id: int
    flight: int
    file: str
    start_unix_s: float
    internal_resistance_ohm: float
    capacity_as: float
    outlier: str | None
    """Why this flight draws more than its history, or None."""


def plan_fleet(
    spec: AgeingSpec, base: VehicleParams = PHANTOM2_E300
) -> tuple[list[VehicleAgeing], list[tuple[FlightTruth, VehicleParams]]]:
    """The trends and every flight (its truth and the profile it flies), seeded."""
    rng = np.random.default_rng(spec.seed)
    trends: list[VehicleAgeing] = []
    flights: list[tuple[FlightTruth, VehicleParams]] = []
    for v in range(spec.vehicles):
        sysid = FIRST_SYSTEM_ID + v
        r0 = float(rng.uniform(*R0_OHM))
        dr = float(rng.uniform(*R_RISE_OHM))
        c0 = float(base.battery.capacity_as * rng.uniform(*C0_FRACTION))
        dc = -float(c0 * rng.uniform(*C_FADE))
        trends.append(VehicleAgeing(v, sysid, r0, dr, c0, dc))
        t = START_UNIX_S + 3600.0 * v
        for k in range(spec.flights):
            if k:
                t += DAY_S * float(rng.uniform(*DAYS_BETWEEN))
            r = (r0 + dr * k) * (1.0 + R_SCATTER * float(rng.standard_normal()))
            c = (c0 + dc * k) * (1.0 + C_SCATTER * float(rng.standard_normal()))
            battery = replace(base.battery, internal_resistance_ohm=r, capacity_as=c)
            vehicle = replace(base, name=f"{base.name}-sys{sysid}-flight{k}", battery=battery)
            outlier = None
            if spec.outlier == (v, k):
                damping = base.motor.viscous_damping_n_m_s_rad * OUTLIER_DAMPING
                vehicle = replace(
                    vehicle, motor=replace(base.motor, viscous_damping_n_m_s_rad=damping)
                )
                outlier = f"motors' viscous damping D_f x {OUTLIER_DAMPING:g} (a worn bearing)"
            name = f"sys{sysid}_flight{k:02d}.mcap"
            flights.append((FlightTruth(v, sysid, k, name, t, r, c, outlier), vehicle))
    return trends, flights


def fly(truth: FlightTruth, vehicle: VehicleParams, path: Path, duration_s: float) -> None:
    """Record one flight of the fleet at ``path``."""
    sim = SyntheticVehicle(
        vehicle,
        HOP,
        SimOptions(pack_count=1),
        VehicleConfig(
            connect=DISCARD,
            speed=0.0,
            duration_s=duration_s,
            start_unix_s=truth.start_unix_s,
            system_id=truth.system_id,
            seed=truth.flight,
            truth_rate_hz=TRUTH_RATE_HZ,
        ),
    )
    meta = {
        "mission": HOP.name,
        "vehicle": vehicle.name,
        "start_unix_s": repr(truth.start_unix_s),
    }
    try:
        with (
            PendingFile(path) as out,
            LogWriter(out.partial, source="uav_energy.sim.ageing_fleet", metadata=meta) as writer,
        ):
            sim.writer = writer
            summary = sim.run()
            sim.write_truth_summary(summary)
    finally:
        sim.link.close()


def make_fleet(spec: AgeingSpec, out_dir: Path, base: VehicleParams = PHANTOM2_E300) -> Path:
    """Fly the fleet into ``out_dir`` (one MCAP per flight) and write its truth beside
    (``fleet_truth.json``, returned)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    trends, flights = plan_fleet(spec, base)
    names = [out_dir / t.file for t, _ in flights] + [out_dir / "fleet_truth.json"]
    check_outputs({str(p): p for p in names})  # before any flight is flown
    for truth, vehicle in flights:
        fly(truth, vehicle, out_dir / truth.file, spec.duration_s)
    path = out_dir / "fleet_truth.json"
    return write_text(path, json.dumps(truth_document(spec, trends, flights), indent=2))


def truth_document(
    spec: AgeingSpec,
    trends: list[VehicleAgeing],
    flights: list[tuple[FlightTruth, VehicleParams]],
) -> dict[str, Any]:
    def realised(t: VehicleAgeing, key: str) -> float | None:
        """The slope per flight of the values the vehicle's flights were given (the line
        plus the scatter): what a report of these flights can see at best."""
        ys = [getattr(f, key) for f, _ in flights if f.vehicle == t.vehicle]
        if len(ys) < 2:
            return None
        return float(np.polyfit(np.arange(len(ys), dtype=float), np.array(ys), 1)[0])

    return {
        "spec": asdict(spec),
        "mission": HOP.name,
        "vehicles": [
            {
                **asdict(t),
                "flights_r_slope_ohm_per_flight": realised(t, "internal_resistance_ohm"),
                "flights_c_slope_as_per_flight": realised(t, "capacity_as"),
            }
            for t in trends
        ],
        "flights": [
            {**asdict(truth), "profile": to_profile_dict(vehicle)} for truth, vehicle in flights
        ],
    }
