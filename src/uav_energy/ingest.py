"""The one ingest loop: items from a source, their samples through the monitor, each
estimate to every sink.

:func:`run` is the only place that loop is written; replays (headless, the dashboard's
player, the warm-up before a window), live runs (headless, the dashboard's feed) all call
it. Batching, pacing and waiting belong to the source side: ``batches`` is any iterable of
item sequences (:class:`ReadAhead` reads a replay ahead in batches; :func:`live_batches`
polls a live source and yields a :class:`Quiet` marker when nothing arrived, so a silent
link still gets predictions and shows as stale).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Generator, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from uav_energy.errors import LogFormatError
from uav_energy.estimator.estimate import Estimate
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.sinks.base import Sink
from uav_energy.sources.replay import ReplayItem


@dataclass(frozen=True)
class Quiet:
    """Nothing arrived: the source's clock reads ``time_ns`` (the monitor predicts if the
    link has been quiet for longer than its stale threshold)."""

    time_ns: int


@dataclass
class RunCounts:
    """What went through the loop."""

    frames: int = 0
    samples: int = 0
    estimates: int = 0
    quiet_estimates: int = 0
    """Estimates made on a quiet link (not from a sample: a replay cannot repeat them)."""


def run(
    batches: Iterable[Sequence[ReplayItem | Quiet]],
    monitor: EnergyMonitor,
    sinks: Sequence[Sink] = (),
    stop: Any = None,
    counts: RunCounts | None = None,
) -> RunCounts:
    """Every item of every batch through ``monitor``; each estimate to each sink, in order.
    A sink with a true ``copy_input`` also gets every item (``write_input``). ``stop`` (an
    event) is looked at between batches."""
    counts = counts if counts is not None else RunCounts()
    writers = [s.write for s in sinks]
    copies = [s.write_input for s in sinks if getattr(s, "copy_input", False)]  # type: ignore[attr-defined]
    update = monitor.update
    frames = samples = estimates = 0
    try:
        for batch in batches:
            for item in batch:
                if type(item) is Quiet:
                    e = monitor.tick_if_quiet(item.time_ns)
                    if e is not None:
                        counts.quiet_estimates += 1
                        for w in writers:
                            w(e)
                    continue
                frames += 1
                for c in copies:
                    c(item)
                for s in item.samples:  # type: ignore[union-attr]
                    samples += 1
                    e = update(s)
                    if e is not None:
                        estimates += 1
                        for w in writers:
                            w(e)
            if stop is not None and stop.is_set():
                break
    finally:
        counts.frames += frames
        counts.samples += samples
        counts.estimates += estimates
    return counts


READ_BATCH = 64
"""Frames read and decoded before they are estimated, in a replay as fast as possible:
keeping each stage's code and data in the CPU caches makes the replay ~15% faster."""


class ReadAhead:
    """``items`` in lists of ``size``, read ahead of their use. A reader's LogFormatError
    comes after the items read before it (everything readable is replayed, then the damage
    is reported). Once ``stop`` is set, reading ends after the batch in use
    (:attr:`interrupted`). ``progress(fraction)`` is told how far into ``span_ns`` from
    ``t0_ns`` the last item of each batch is (about every 1%)."""

    def __init__(
        self,
        items: Iterable[ReplayItem],
        size: int,
        stop: Any = None,
        *,
        progress: Callable[[float], None] | None = None,
        t0_ns: int = 0,
        span_ns: int = 1,
    ) -> None:
        self._items, self._size, self._stop = items, size, stop
        self._progress, self._t0, self._span = progress, t0_ns, max(span_ns, 1)
        self.interrupted = False

    def __iter__(self) -> Generator[list[ReplayItem], None, None]:
        batch: list[ReplayItem] = []
        stop = self._stop
        next_progress = 0.0
        progress = self._progress
        try:
            for item in self._items:
                batch.append(item)
                if len(batch) >= self._size:
                    yield batch
                    if progress is not None:
                        frac = (item.time_ns - self._t0) / self._span
                        if frac >= next_progress:
                            progress(frac)
                            next_progress = frac + 0.01
                    batch = []
                    if stop is not None and stop.is_set():
                        self.interrupted = True
                        return
        except LogFormatError:
            if batch:
                yield batch
            raise
        if batch:
            yield batch


def live_batches(
    source: Any,
    *,
    stop: Any = None,
    duration_s: float | None = None,
    idle_sleep_s: float = 0.005,
    quiet: bool = True,
    on_wait: Callable[[float], None] | None = None,
    between: Callable[[], None] | None = None,
    wall_ns: Callable[[], int] = time.time_ns,
) -> Generator[Sequence[ReplayItem | Quiet], None, None]:
    """What a live source received, one poll at a time, until ``stop`` is set or
    ``duration_s`` wall seconds have passed. An empty poll yields ``[Quiet(now)]`` (with
    ``quiet``) and sleeps ``idle_sleep_s``; ``on_wait(seconds)`` is called on each empty
    poll until a vehicle's heartbeat arrived; ``between()`` after every poll."""
    wall0 = time.monotonic()
    while not (stop is not None and stop.is_set()):
        if duration_s is not None and time.monotonic() - wall0 >= duration_s:
            return
        items = source.poll()
        if items:
            yield items
        else:
            if quiet:
                yield (Quiet(source.clock.time_ns(wall_ns())),)
            if on_wait is not None and not source.stats.vehicle_heartbeats:
                on_wait(time.monotonic() - wall0)
        if between is not None:
            between()
        if not items:
            time.sleep(idle_sleep_s)


class InputCopy:
    """A sink that only copies the input into an export (the warm-up before a window)."""

    copy_input = True

    def __init__(self, write_input: Callable[[ReplayItem], None]) -> None:
        self.write_input = write_input

    def write(self, estimate: Estimate) -> None:
        pass
