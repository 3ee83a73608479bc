"""The point of no return from where the vehicle is, for the mission panel.

:func:`no_return_from` takes what the monitor priced the rest of the mission from (a
:class:`~uav_energy.estimator.estimate.PricingState`: position, mission, target, the packs
as they are, the vehicle, F_e, the reserve) and asks the planner
(:mod:`uav_energy.planner.no_return`) where along the rest of the route the vehicle can
last turn home with the reserve: the rest of the mission is priced leg by leg with the
monitor's pricer (:func:`~uav_energy.planner.pricing.price_legs` on the packs as they are),
scanned and bisected as `uav-energy plan` does. Nothing is priced here.

:class:`NoReturnWatch` does it off both the ingest and the UI thread: the ingest worker
leaves the newest pricing state in the :class:`~.state.StateBuffer` (one attribute swap);
the watch's own worker takes it at most once a period (and only when a newer one came:
the route was re-priced), computes, and hands the result back to the buffer, where the
next snapshot carries it.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Protocol

from uav_energy.errors import UavEnergyError
from uav_energy.estimator import load_source as rung
from uav_energy.estimator.estimate import PricingState
from uav_energy.planner.no_return import HOME_M, point_of_no_return, scan
from uav_energy.planner.pricing import price_legs

AHEAD = "ahead"
PASSED = "passed"
NONE = "none"
"""Home is within reach from every point of the rest of the route."""
NOT_AVAILABLE = "n/a"

PERIOD_S = 1.0
"""At most one computation a wall second."""
MAX_DUTY = 0.25
"""After a computation the watch waits at least 1 / MAX_DUTY times as long as it took, so it
works at most MAX_DUTY / (1 + MAX_DUTY), a fifth, of the time (of a core, or of the GIL)."""


@dataclass(frozen=True)
class NoReturn:
    """Where the vehicle can last turn home with the reserve, seen from ``time_ns``."""

    time_ns: int
    """Source time of the pricing state it was computed from."""
    status: str
    """AHEAD, PASSED (home cannot be reached with the reserve from here), NONE or n/a."""
    reason: str = ""
    """Why n/a; or what the figure assumes."""
    waypoint_index: int | None = None
    """The mission's index (0-based) of the waypoint that ends the leg the point lies on."""
    leg_progress: float | None = None
    """0..1 the leg flown, 1..2 the hold at its waypoint spent (as `plan`)."""
    distance_ahead_m: float | None = None
    """Along the route from where the vehicle is."""
    time_ahead_s: float | None = None
    """Flying the route from where the vehicle is."""


def no_return_from(state: PricingState) -> NoReturn:
    """The point of no return on the rest of the route, from ``state`` (see the module)."""
    t = state.time_ns
    if state.load_source in (rung.NONE, ""):
        return NoReturn(t, NOT_AVAILABLE, "no load: the packs' state has no evidence")
    if state.load_source == rung.CURRENT_ONLY:
        return NoReturn(
            t,
            NOT_AVAILABLE,
            "current only: the route is priced from rotor speeds, which the data lacks",
        )
    m = state.mission
    wps = m.waypoints[state.target_index :]
    if not wps:
        return NoReturn(t, NOT_AVAILABLE, "no waypoint left")
    if state.first_hold_s is not None:
        wps = (replace(wps[0], hold_s=state.first_hold_s), *wps[1:])
    note = ""
    if state.return_point_m is not None and tuple(state.return_point_m) != HOME_M:
        note = "to home (the monitor's return check flies to the DLC source)"
    try:
        rest = replace(
            m,
            start_m=state.position_m,
            waypoints=wps,
            wind_force_n=(0.0, 0.0, 0.0),
            external_force_n=state.external_force_n,
        )
        plan = price_legs(
            rest,
            state.vehicle,
            packs=len(state.bank.packs),
            reserve=state.reserve_as,
            current_mode=state.current_mode,  # type: ignore[arg-type]
            bank=state.bank,
        )
        pnr = point_of_no_return(plan, scan(plan))
    except UavEnergyError as err:  # a leg the vehicle cannot fly, a position off the map
        return NoReturn(t, NOT_AVAILABLE, f"the rest of the route cannot be priced: {err}")
    if pnr is None:
        return NoReturn(t, NONE, note)
    return NoReturn(
        t,
        AHEAD if pnr.can_return else PASSED,
        note,
        state.target_index + pnr.leg,
        pnr.progress,
        pnr.distance_m,
        pnr.time_s,
    )


class PricingSource(Protocol):
    """What the watch needs of the buffer (:class:`~.state.StateBuffer`)."""

    def take_pricing(self) -> tuple[int, PricingState] | None:
        """The newest pricing state not taken yet, with the buffer's generation."""

    def set_no_return(self, generation: int, info: NoReturn) -> None:
        """Keep ``info`` unless the buffer was reset since ``generation``."""


class NoReturnWatch:
    """Computes :func:`no_return_from` on the newest pricing state, at most once a
    ``period_s`` (longer after a slow computation, :data:`MAX_DUTY`), in the thread that
    calls :meth:`run` (the dashboard's "no-return" worker) or :meth:`step` (tests)."""

    def __init__(
        self,
        source: PricingSource,
        *,
        period_s: float = PERIOD_S,
        clock: Callable[[], float] = time.perf_counter,
        compute: Callable[[PricingState], NoReturn] = no_return_from,
    ) -> None:
        self.source = source
        self.period_s = period_s
        self._clock = clock
        self._compute = compute
        self._stop = threading.Event()
        self.computed = 0
        self.last_compute_s = 0.0
        """Wall time the last computation took (measured, for the docs; no test asserts it)."""

    def step(self) -> bool:
        """Compute once if a new pricing state is waiting; whether one was."""
        taken = self.source.take_pricing()
        if taken is None:
            return False
        generation, state = taken
        start = self._clock()
        info = self._compute(state)
        self.last_compute_s = self._clock() - start
        self.computed += 1
        self.source.set_no_return(generation, info)
        return True

    def run(self) -> None:
        """Step until :meth:`stop`, waiting a period (or 1 / MAX_DUTY of the last
        computation) in between."""
        while not self._stop.is_set():
            self._stop.wait(self.pause_s(self.step()))

    def pause_s(self, computed: bool) -> float:
        """How long to wait before the next step: a period, or 1 / MAX_DUTY times the
        computation that just ran when that is longer."""
        if not computed:
            return self.period_s
        return max(self.period_s, self.last_compute_s / MAX_DUTY)

    def stop(self) -> None:
        self._stop.set()
