"""What one step of the monitor hands to the sinks: an :class:`Estimate`, the prediction with
the state it was made from, so that no sink (export, publisher, dashboard, summaries) reads
the monitor itself."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from uav_energy.estimator.adaptation import ModelFit
from uav_energy.estimator.prediction import Alert, MotorState, PackWells, Prediction
from uav_energy.missions.waypoint import Waypoint
from uav_energy.records import fast_init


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

    @property
    def time_ns(self) -> int:
        return self.prediction.time_ns
