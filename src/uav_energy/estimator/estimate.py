"""What one step of the monitor hands to the sinks: an :class:`Estimate`, the prediction with
the state it was made from, so that no sink (export, publisher, dashboard, summaries) reads
the monitor itself."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

from uav_energy.estimator.adaptation import ModelFit
from uav_energy.estimator.prediction import Alert, MotorState, PackWells, Prediction
from uav_energy.missions.mission import Mission
from uav_energy.missions.waypoint import Waypoint
from uav_energy.model.pack import PackBank
from uav_energy.model.params import VehicleParams
from uav_energy.records import fast_init

if TYPE_CHECKING:
    from uav_energy.estimator.forecast import MonitorState, Priced

Vec3 = tuple[float, float, float]


@fast_init
@dataclass(frozen=True)
class MonitorContext:
    """The monitor's view of the link and the mission at an estimate (what a dashboard shows
    beside the numbers)."""

    last_seen_ns: Mapping[str, int]
    """Source time each input kind was last seen (read-only)."""
    stale_after_s: Mapping[str, float]
    system_id: int | None
    autopilot: int | None
    samples: int
    mission_name: str | None
    waypoints: tuple[Waypoint, ...]
    target_index: int
    hovering: bool
    elapsed_ms: int
    """Milliseconds since the first sample (a MAVLink time_boot_ms)."""


@fast_init
@dataclass(frozen=True)
class PricingState:
    """What the monitor priced the rest of the mission from, as values (all immutable): for
    a consumer that prices from where the vehicle is without reading the monitor (the
    dashboard's point of no return, with :mod:`uav_energy.planner.no_return`)."""

    time_ns: int
    position_m: Vec3
    mission: Mission
    target_index: int
    first_hold_s: float | None
    """The hold left at the target when hovering there (None: not there yet)."""
    bank: PackBank
    vehicle: VehicleParams
    """The vehicle the monitor prices with (the learnt one when adapting)."""
    external_force_n: Vec3
    reserve_as: float
    current_mode: str
    load_source: str
    return_point_m: Vec3 | None
    """Where the monitor's safe-return check flies to (home, or the DLC source)."""


@fast_init
@dataclass(frozen=True)
class Estimate:
    """One prediction and what goes with it: each motor now, the packs' wells, the alerts
    raised since the previous estimate, and the monitor's context."""

    prediction: Prediction
    motors: MotorState
    wells: PackWells
    new_alerts: tuple[Alert, ...]
    context: MonitorContext
    model: ModelFit | None = None
    """The learnt vehicle, when it changed since the last estimate (at most once a
    ``MODEL_PERIOD_NS``); None otherwise."""
    pricing: PricingState | None = None
    """What the rest of the mission was priced from, on the estimates where it was
    re-priced (once a ``mission_period_s``, and when the route changed); None otherwise."""

    @property
    def time_ns(self) -> int:
        return self.prediction.time_ns


def pricing_state(mon: MonitorState, priced: Priced | None, now_ns: int) -> PricingState | None:
    """What the rest of the mission was priced from, if ``priced`` was priced at ``now_ns``
    (the monitor's last price of the mission; read while the monitor is not changing)."""
    mission, pos = mon.route.mission, mon.position
    if priced is None or priced.time_ns != now_ns or mission is None or pos is None:
        return None
    route = mon.route.remaining(pos, now_ns)
    if route is None:
        return None
    c = mon.config
    force = mon.external_force_n()
    return PricingState(
        now_ns,
        pos,
        mission,
        route.target_index,
        route.first_hold_s,
        mon.bank,
        mon.vehicle,
        (float(force[0]), float(force[1]), float(force[2])),
        mon.reserve_as,
        c.current_mode,
        mon.load_source,
        mon.route.return_point(c.return_target, mon.dlc_source()),
    )
