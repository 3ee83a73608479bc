"""Fixed dashboard states for screenshots and tests: hand-made monitor records (so a change
in the estimator's numbers does not move the snapshots), and a fake live source."""

from __future__ import annotations

import threading
import time
from dataclasses import replace
from pathlib import Path
from types import MappingProxyType, SimpleNamespace

from uav_energy.dashboard.no_return import AHEAD, PASSED, NoReturn
from uav_energy.dashboard.state import History, LinkInfo, PlaybackInfo, Snapshot
from uav_energy.estimator.adaptation import ModelFit
from uav_energy.estimator.current_fit import CurrentFitState
from uav_energy.estimator.pack_fit import PackFitState
from uav_energy.estimator.prediction import Alert, Band, MotorState, PackWells, Prediction
from uav_energy.mavlink.connection import LinkStats
from uav_energy.missions import load_mission
from uav_energy.sources.live import LiveStats
from uav_energy.sources.replay import ReplayItem, ReplaySource

REPO = Path(__file__).resolve().parents[2]
SURVEY_LOG = REPO / "replay_logs" / "survey_drain.mcap"
NS = 1_000_000_000
T0 = 1_800_000_000 * NS
ELAPSED_S = 200.0
NOW = T0 + int(ELAPSED_S * NS)

OK_PREDICTION = Prediction(
    time_ns=NOW,
    elapsed_s=ELAPSED_S,
    data_status="ok",
    energy_status="ok",
    remaining_flight_time_s=398.0,
    remaining_flight_time_to_reserve_s=339.0,
    remaining_flight_time_band_s=Band(390.0, 406.0),
    predicted_flight_end_s=598.0,
    mission_remaining_time_s=290.0,
    mission_remaining_energy_j=410_000.0,
    mission_remaining_charge_as=28_000.0,
    mission_feasible=True,
    mission_margin_s=95.0,
    mission_margin_band_s=Band(80.0, 110.0),
    return_time_s=40.0,
    return_charge_as=2_600.0,
    return_margin_s=290.0,
    return_now=False,
    available_charge_as=36_000.0,
    bound_charge_as=28_000.0,
    state_of_charge=0.726,
    active_pack=0,
    battery_current_a=66.4,
    load_current_a=65.8,
    measured_current_a=66.0,
    current_error_a=0.5,
    consumed_model_as=19_717.0,
    consumed_measured_as=19_548.0,
    consumed_error_as=169.0,
    dlc_distance_m=341.9,
    dlc_harvested_power_w=51.9,
    dlc_required_source_power_w=210.0,
    dlc_required_source_power_feasible=True,
    dlc_charging_time_needed_s=420.0,
    dlc_max_source_distance_m=520.0,
)
WARNING_PREDICTION = replace(
    OK_PREDICTION,
    remaining_flight_time_s=95.0,
    remaining_flight_time_to_reserve_s=36.0,
    remaining_flight_time_band_s=Band(91.0, 99.0),
    mission_feasible=True,
    mission_margin_s=22.0,
    mission_margin_band_s=Band(12.0, 32.0),
    return_margin_s=-7.0,
    energy_status="warning",
    state_of_charge=0.21,
    available_charge_as=4_000.0,
    bound_charge_as=11_000.0,
)
STALE_PREDICTION = replace(
    OK_PREDICTION, data_status="stale: rotors, battery", stale=("rotors", "battery")
)

MOTORS = MotorState(
    time_ns=NOW,
    speeds_rad_s=(1040.0, 1012.0, 1055.0, 1001.0),
    accels_rad_s2=(0.0,) * 4,
    currents_a=(27.4, 25.9, 28.2, 25.1),
    voltages_v=(16.4,) * 4,
    powers_w=(449.0, 425.0, 462.0, 412.0),
    hover_speed_rad_s=917.0,
    measured_currents_a=(float("nan"),) * 4,
)
WELLS = PackWells(
    time_ns=NOW,
    available_charge_as=(8_100.0, 12_600.0),
    bound_charge_as=(15_000.0, 23_400.0),
    roles=("discharging", "charging"),
    capacity_as=36_000.0,
    splitting_factor=0.35,
)
ALERTS = (
    Alert(T0 + NS, 1.0, "swap0", "warning", "pack 2 charging under the laser"),
    Alert(T0 + 150 * NS, 150.0, "wind", "warning", "wind picked up: load above the plan"),
)
HISTORY = History(
    power_w=tuple(1700.0 + 300.0 * ((i * 7) % 11) / 10 for i in range(120)),
    remaining_s=tuple(520.0 - i for i in range(120)),
    state_of_charge=tuple(85.0 - 0.1 * i for i in range(120)),
)
LAST_SEEN = {
    "rotors": NOW - 20_000_000,
    "battery": NOW - 400_000_000,
    "position": NOW - 100_000_000,
    "heartbeat": NOW - 900_000_000,
}
MODEL_FIT = ModelFit(
    time_ns=NOW - 300_000_000,
    adapting=True,
    note=(
        "current model from 1234 battery reports (3 outliers left out); drawable charge "
        "from 41 remaining-% steps; splitting factor and rate constant kept (one flight "
        "does not separate them)"
    ),
    current=CurrentFitState(
        values=(4.04, 0.0185, 2.3e-6, 0.00404, 2.6),
        sigmas=(0.19, 0.0017, 0.2e-6, 0.00121, 0.4),
        prior=(3.85, 0.0193, 2.17e-6, 0.00404, 2.0),
        updates=1234,
        outliers=3,
        stale=0,
        residual_rms_a=1.2,
    ),
    pack=PackFitState(
        drawable_as=12_450.0,
        drawable_sigma_as=150.0,
        prior_drawable_as=12_600.0,
        prior_source="profile",
        steps=41,
        rounding=None,
        packs_seen=(0, 1),
    ),
    model_current_sigma_a=0.7,
)
"""Fitting well: residual 1.2 A rms of 66 A measured (1.8%), 3 outliers in 1234 reports."""
WARNING_MODEL_FIT = replace(
    MODEL_FIT,
    note="current model from 240 battery reports (31 outliers left out); packs: the "
    "profile's full packs (no remaining % reported yet)",
    current=replace(MODEL_FIT.current, updates=240, outliers=31, residual_rms_a=9.5),
    pack=None,
)
"""Fitting badly: residual 9.5 A rms (14% of 66 A), 31 outliers in 240 reports (13%)."""
NO_RETURN_AHEAD = NoReturn(NOW, AHEAD, "", 16, 0.42, 310.0, 41.0)
"""42% along the leg to waypoint 17 (index 16), 310 m and 41 s ahead."""
NO_RETURN_PASSED = NoReturn(NOW, PASSED, "", 14, 0.0, 0.0, 0.0)
LINK = LinkInfo(
    kind="live",
    description="udpin:127.0.0.1:14550",
    messages_per_s=1012.0,
    frames=203_450,
    seconds_since_last_frame=0.01,
    mission_downloaded=True,
)


def snapshot(prediction: Prediction | None = OK_PREDICTION, **changes: object) -> Snapshot:
    mission = load_mission("survey")
    base = Snapshot(
        version=1,
        prediction=prediction,
        motors=MOTORS,
        wells=WELLS,
        alerts=ALERTS,
        now_ns=NOW,
        last_seen_ns=MappingProxyType(dict(LAST_SEEN)),
        system_id=1,
        autopilot=3,
        samples=160_200,
        mission_name=mission.name,
        waypoints=mission.waypoints,
        target_index=14,
        hovering=False,
        history=HISTORY,
        link=LINK,
        model_fit=MODEL_FIT,
        no_return=NO_RETURN_AHEAD,
    )
    return replace(base, **changes)  # type: ignore[arg-type]


def ok_snapshot() -> Snapshot:
    return snapshot(OK_PREDICTION)


def warning_snapshot() -> Snapshot:
    return snapshot(
        WARNING_PREDICTION,
        wells=replace(
            WELLS,
            available_charge_as=(0.0, 4_000.0),
            bound_charge_as=(2_000.0, 9_000.0),
            roles=("idle", "discharging"),
        ),
        model_fit=WARNING_MODEL_FIT,
        no_return=NO_RETURN_PASSED,
    )


def stale_snapshot() -> Snapshot:
    """The stream stopped 6 s ago: rotors and battery are past their limits."""
    return snapshot(
        STALE_PREDICTION,
        now_ns=NOW + 6 * NS,
        link=replace(LINK, messages_per_s=0.0, seconds_since_last_frame=6.0),
    )


def replay_snapshot() -> Snapshot:
    return snapshot(
        OK_PREDICTION,
        link=LinkInfo(
            kind="replay", description="survey_drain.mcap", messages_per_s=50.0, frames=10_029
        ),
        playback=PlaybackInfo(position_s=200.0, start_s=0.0, end_s=603.6, speed=2.0, paused=True),
    )


class FakeLiveSource:
    """Replays the first ``seconds`` of a log as a live link would deliver it (a chunk per
    poll), then falls silent; its clock goes on at wall rate from the last frame."""

    def __init__(
        self,
        path: Path = SURVEY_LOG,
        seconds: float = 8.0,
        per_poll: int = 200,
        started: bool = True,
    ) -> None:
        src = ReplaySource(path, end_s=seconds)
        self.items: list[ReplayItem] = list(src)
        src.close()
        self.per_poll = per_poll
        self.started = threading.Event()
        if started:
            self.started.set()
        self.stats = LiveStats()
        self.link = SimpleNamespace(stats=LinkStats())
        self.system_id: int | None = None
        self.autopilot: int | None = None
        self._next = 0
        self._last_wall: float | None = None
        self._last_ns = self.items[0].time_ns
        fake = self

        class _Clock:
            def time_ns(self, wall_ns: int) -> int:
                if fake._last_wall is None:
                    return fake._last_ns
                return fake._last_ns + int((time.monotonic() - fake._last_wall) * NS)

        self.clock = _Clock()

    @property
    def exhausted(self) -> bool:
        return self._next >= len(self.items)

    def poll(self) -> list[ReplayItem]:
        if not self.started.is_set():
            return []
        out = self.items[self._next : self._next + self.per_poll]
        self._next += len(out)
        if out:
            self._last_wall = time.monotonic()
            self._last_ns = out[-1].time_ns
            self.stats.frames += len(out)
            self.stats.last_frame_wall_s = self._last_wall
            self.system_id = 1
            self.autopilot = 3
        return out

    def seconds_since_last_frame(self) -> float | None:
        return None if self._last_wall is None else time.monotonic() - self._last_wall

    def close(self) -> None:
        pass
