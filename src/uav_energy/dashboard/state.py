"""The hand-over between the ingest worker and the screen.

The worker calls :meth:`StateBuffer.record` after each prediction (and the small ``set_*``
methods for link, playback and clock); it copies what the screen needs out of the monitor
while the monitor is not changing (the worker is the only thread that touches it). The
screen calls :meth:`StateBuffer.snapshot` at its refresh rate and gets an immutable
:class:`Snapshot`; a lock guards the few attribute swaps in between, so neither side ever
waits for the other for longer than a copy of the bounded history.
"""

from __future__ import annotations

import math
import threading
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Protocol

from uav_energy.estimator.adaptation import ModelFit
from uav_energy.estimator.config import DEFAULT_STALE_AFTER_S
from uav_energy.estimator.prediction import Alert, MotorState, PackWells, Prediction
from uav_energy.missions.waypoint import Waypoint

if TYPE_CHECKING:
    from uav_energy.dashboard.no_return import NoReturn
    from uav_energy.estimator.estimate import Estimate, PricingState

NS = 1_000_000_000
NEEDED_KINDS = ("rotors", "battery", "position", "heartbeat")
"""The inputs the monitor needs, in the order the link panel lists them."""


@dataclass(frozen=True)
class LinkInfo:
    """Where the data comes from and how well it arrives (filled in by the feed)."""

    kind: str = "live"
    """"live" or "replay"."""
    description: str = ""
    """The connection string or the log's file name."""
    messages_per_s: float | None = None
    """Frames per second (live: wall time; replay: log time)."""
    frames: int = 0
    bad_data: int = 0
    """Garbage, truncated or wrongly checksummed frames (link.stats.bad_data)."""
    bad_signature: int = 0
    reconnects: int = 0
    seconds_since_last_frame: float | None = None
    """Live: wall seconds since any frame arrived (None before the first)."""
    mission_downloaded: bool = False
    mission_error: str | None = None
    exporting_to: str | None = None
    """Live: the MCAP file predictions are being exported to, None when not exporting."""
    exported: int = 0
    """Predictions written to the current export."""
    problem: str | None = None
    """What ended the stream early (a damaged log, a link error)."""


@dataclass(frozen=True)
class PlaybackInfo:
    """Where a replay is, in seconds since the log's first message."""

    position_s: float
    start_s: float
    end_s: float
    speed: float
    paused: bool
    seeking_to_s: float | None = None
    """A seek is being carried out (the log is re-run as fast as possible up to here)."""
    finished: bool = False

    @property
    def fraction(self) -> float:
        span = self.end_s - self.start_s
        return 0.0 if span <= 0 else min(max((self.position_s - self.start_s) / span, 0.0), 1.0)


@dataclass(frozen=True)
class History:
    """The last N predictions' plotted values, oldest first (each series skips the
    predictions where its value is unknown)."""

    power_w: tuple[float, ...] = ()
    remaining_s: tuple[float, ...] = ()
    state_of_charge: tuple[float, ...] = ()


@dataclass(frozen=True, eq=False)
class Snapshot:
    """Everything one screen refresh shows. Compared by identity: a new snapshot is a new
    state (Textual's reactive then repaints), the same one is not repainted."""

    version: int = 0
    prediction: Prediction | None = None
    motors: MotorState | None = None
    wells: PackWells | None = None
    alerts: tuple[Alert, ...] = ()
    now_ns: int | None = None
    """The source time the screen is at (the monitor's newest sample, or the live clock
    while nothing arrives)."""
    last_seen_ns: Mapping[str, int] = field(default_factory=lambda: MappingProxyType({}))
    stale_after_s: Mapping[str, float] = field(
        default_factory=lambda: MappingProxyType(dict(DEFAULT_STALE_AFTER_S))
    )
    system_id: int | None = None
    autopilot: int | None = None
    samples: int = 0
    mission_name: str | None = None
    waypoints: tuple[Waypoint, ...] = ()
    target_index: int = 0
    hovering: bool = False
    history: History = field(default_factory=History)
    link: LinkInfo = field(default_factory=LinkInfo)
    playback: PlaybackInfo | None = None
    model_fit: ModelFit | None = None
    """The latest learnt vehicle the monitor reported (estimates carry one only when it
    changed, at most once a second; this is the last of them, None before any)."""
    no_return: NoReturn | None = None
    """The point of no return on the rest of the route (:mod:`.no_return`), None before the
    first is computed."""

    def age_s(self, kind: str) -> float | None:
        """Seconds since the last sample of ``kind`` (None: never seen)."""
        seen = self.last_seen_ns.get(kind)
        if seen is None or self.now_ns is None:
            return None
        return max(self.now_ns - seen, 0) / NS

    def is_stale(self, kind: str) -> bool:
        """The monitor said so, or the sample is older than the monitor's limit."""
        p = self.prediction
        if p is not None and any(s == kind or s.startswith(kind + ":") for s in p.stale):
            return True
        age = self.age_s(kind)
        limit = self.stale_after_s.get(kind)
        return age is not None and limit is not None and age > limit

    @property
    def any_stale(self) -> bool:
        return any(self.is_stale(k) for k in NEEDED_KINDS) or bool(
            self.prediction and self.prediction.stale
        )


def total_rotor_power_w(motors: MotorState) -> float:
    """The sum of the four motors' electrical power (the monitor's per-motor P = I V)."""
    return float(sum(p for p in motors.powers_w if math.isfinite(p)))


class StateBuffer:
    """Latest state plus a bounded history; written by the worker, read by the screen."""

    def __init__(self, history_length: int = 600) -> None:
        self.history_length = history_length
        self._lock = threading.Lock()
        self._version = 0
        self._cached: Snapshot | None = None
        self._generation = 0
        """Counts the resets: a point of no return computed before one is dropped."""
        self._link = LinkInfo()
        self._playback: PlaybackInfo | None = None
        self._clear()

    def _clear(self) -> None:
        n = self.history_length
        self._power: deque[float] = deque(maxlen=n)
        self._remaining: deque[float] = deque(maxlen=n)
        self._soc: deque[float] = deque(maxlen=n)
        self._prediction: Prediction | None = None
        self._motors: MotorState | None = None
        self._wells: PackWells | None = None
        self._alerts: tuple[Alert, ...] = ()
        self._now_ns: int | None = None
        self._last_seen: Mapping[str, int] = MappingProxyType({})
        self._stale_after: Mapping[str, float] = MappingProxyType(dict(DEFAULT_STALE_AFTER_S))
        self._system_id: int | None = None
        self._autopilot: int | None = None
        self._samples = 0
        self._mission_name: str | None = None
        self._waypoints: tuple[Waypoint, ...] = ()
        self._target_index = 0
        self._hovering = False
        self._model_fit: ModelFit | None = None
        self._pricing: PricingState | None = None
        self._no_return: NoReturn | None = None

    # --- worker side -------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the flight (a replay starting over); link and playback info stay."""
        with self._lock:
            self._clear()
            self._generation += 1
            self._version += 1

    def write(self, estimate: Estimate) -> None:
        """The sink protocol: keep the estimate for the UI (call from the ingest thread)."""
        prediction, motors, ctx = estimate.prediction, estimate.motors, estimate.context
        alerts = self._alerts + estimate.new_alerts if estimate.new_alerts else self._alerts
        with self._lock:
            self._prediction = prediction
            self._motors = motors
            self._wells = estimate.wells
            self._alerts = alerts
            self._now_ns = prediction.time_ns
            self._last_seen = ctx.last_seen_ns
            self._stale_after = ctx.stale_after_s
            self._system_id = ctx.system_id
            self._autopilot = ctx.autopilot
            self._samples = ctx.samples
            self._mission_name = ctx.mission_name
            self._waypoints = ctx.waypoints
            self._target_index = ctx.target_index
            self._hovering = ctx.hovering
            self._power.append(total_rotor_power_w(motors))
            if prediction.remaining_flight_time_s is not None:
                self._remaining.append(prediction.remaining_flight_time_s)
            self._soc.append(100.0 * prediction.state_of_charge)
            if estimate.model is not None:  # sparse: the last one stays until a new one
                self._model_fit = estimate.model
            if estimate.pricing is not None:  # sparse too: for the no-return watch
                self._pricing = estimate.pricing
            self._version += 1

    def set_now(self, now_ns: int) -> None:
        """The source clock moved on without a prediction (a live link gone quiet)."""
        with self._lock:
            if now_ns != self._now_ns:
                self._now_ns = now_ns
                self._version += 1

    def set_link(self, link: LinkInfo) -> None:
        with self._lock:
            if link != self._link:
                self._link = link
                self._version += 1

    def set_playback(self, playback: PlaybackInfo) -> None:
        with self._lock:
            if playback != self._playback:
                self._playback = playback
                self._version += 1

    # --- the no-return watch's side (:mod:`.no_return`) --------------------------------------
    def take_pricing(self) -> tuple[int, PricingState] | None:
        """The newest pricing state not taken yet (and the generation it belongs to)."""
        with self._lock:
            state, self._pricing = self._pricing, None
            return None if state is None else (self._generation, state)

    def set_no_return(self, generation: int, info: NoReturn) -> None:
        with self._lock:
            if generation == self._generation and info != self._no_return:
                self._no_return = info
                self._version += 1

    # --- screen side -------------------------------------------------------------------------
    @property
    def version(self) -> int:
        return self._version

    def snapshot(self) -> Snapshot:
        """The current state as one immutable record (the same object until it changes)."""
        with self._lock:
            cached = self._cached
            if cached is not None and cached.version == self._version:
                return cached
            snap = Snapshot(
                version=self._version,
                prediction=self._prediction,
                motors=self._motors,
                wells=self._wells,
                alerts=self._alerts,
                now_ns=self._now_ns,
                last_seen_ns=self._last_seen,
                stale_after_s=self._stale_after,
                system_id=self._system_id,
                autopilot=self._autopilot,
                samples=self._samples,
                mission_name=self._mission_name,
                waypoints=self._waypoints,
                target_index=self._target_index,
                hovering=self._hovering,
                history=History(tuple(self._power), tuple(self._remaining), tuple(self._soc)),
                link=self._link,
                playback=self._playback,
                model_fit=self._model_fit,
                no_return=self._no_return,
            )
            self._cached = snap
            return snap


class StateSource(Protocol):
    """What the app reads: anything with ``snapshot()`` (a :class:`StateBuffer`, or a fixed
    snapshot for screenshots and tests)."""

    def snapshot(self) -> Snapshot: ...


class FixedState:
    """A state that never changes: for screenshots, snapshot tests and demos of a layout."""

    def __init__(self, snapshot: Snapshot) -> None:
        self._snapshot = snapshot

    def snapshot(self) -> Snapshot:
        return self._snapshot
