"""A live MAVLink link driven through the monitor, for the dashboard.

The same loop as :func:`uav_energy.pipeline.run_live` (poll, update, keep ticking on the
vehicle's clock while nothing arrives so staleness shows), recording into a
:class:`StateBuffer` instead of printing, plus the export the user switches on and off.
:meth:`LiveFeed.run` runs in the dashboard's worker thread; :meth:`toggle_export` and
:meth:`stop` may be called from any thread (the exporter itself is only opened, written
and finished by the worker).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator, Sequence
from datetime import datetime
from pathlib import Path
from typing import Any, Protocol

from uav_energy.dashboard.state import LinkInfo, StateBuffer
from uav_energy.errors import UavEnergyError
from uav_energy.estimator.estimate import Estimate
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.gc_policy import fewer_collections
from uav_energy.ingest import Quiet, live_batches, run
from uav_energy.sinks.export import PredictionExporter
from uav_energy.sources.replay import ReplayItem

LINK_PERIOD_S = 0.1
"""How often (wall) the link figures are handed to the buffer."""
RATE_WINDOW_S = 1.0


class Source(Protocol):
    """What the feed needs of a source (:class:`uav_energy.sources.live.LiveSource`)."""

    stats: Any
    link: Any
    clock: Any
    system_id: int | None
    autopilot: int | None

    def poll(self) -> list[Any]: ...

    def seconds_since_last_frame(self) -> float | None: ...


def timestamped_export_path(directory: Path | None = None, now: datetime | None = None) -> Path:
    """uav-energy-live-YYYYmmdd-HHMMSS.mcap in ``directory`` (the working directory)."""
    stamp = (now or datetime.now()).strftime("%Y%m%d-%H%M%S")
    return (directory or Path.cwd()) / f"uav-energy-live-{stamp}.mcap"


class LiveFeed:
    def __init__(
        self,
        source: Source,
        monitor: EnergyMonitor,
        buffer: StateBuffer,
        *,
        description: str = "",
        export_path: Path | None = None,
        export_now: bool = False,
        copy_input: bool = False,
        export_metadata: dict[str, str] | None = None,
        publisher: Any = None,
        idle_sleep_s: float = 0.005,
        wall_ns: Callable[[], int] = time.time_ns,
        clock: Callable[[], float] = time.monotonic,
        make_exporter: Callable[..., PredictionExporter] = PredictionExporter,
    ) -> None:
        self.source = source
        self.monitor = monitor
        self.buffer = buffer
        self.description = description
        self.export_path = export_path
        self.copy_input_to_export = copy_input
        self.export_metadata = dict(export_metadata or {})
        self.publisher = publisher
        self.idle_sleep_s = idle_sleep_s
        self._wall_ns = wall_ns
        self._clock = clock
        self._make_exporter = make_exporter
        self._stop = threading.Event()
        self._export_wanted = export_now
        self.exporter: PredictionExporter | None = None
        self.exporting_to: Path | None = None
        self.exports: list[Path] = []
        self.frames = 0
        self.samples = 0
        self.predictions = 0
        self.problem: str | None = None
        self._rate: float | None = None
        self._rate_t = clock()
        self._rate_frames = 0
        self._last_link = -1e9

    # --- controls (any thread) ---------------------------------------------------------------
    def toggle_export(self) -> None:
        """Start exporting predictions to MCAP, or finish the file being written."""
        self._export_wanted = not self._export_wanted

    @property
    def export_wanted(self) -> bool:
        return self._export_wanted

    def stop(self) -> None:
        self._stop.set()

    # --- the loop (the worker thread) --------------------------------------------------------
    def run(self) -> None:
        """:func:`uav_energy.ingest.run` over the live source into this feed (a sink: the
        buffer, the export while it is on, the publisher), until :meth:`stop`."""
        try:
            with fewer_collections():  # the receiver thread must not wait on long scans
                self._apply_export()
                run(self._batches(), self.monitor, [self])
        finally:
            self._close_export()
            self._publish_link(force=True)

    def _batches(self) -> Iterator[Sequence[ReplayItem | Quiet]]:
        def between() -> None:
            self._publish_link()
            self._apply_export()

        for batch in live_batches(
            self.source,
            stop=self._stop,
            idle_sleep_s=self.idle_sleep_s,
            between=between,
            wall_ns=self._wall_ns,
        ):
            first = batch[0]
            if type(first) is Quiet and self.monitor.last_seen_ns:
                self.buffer.set_now(first.time_ns)  # the source clock moves on
            yield batch

    # --- the sink side -----------------------------------------------------------------------
    copy_input = True
    """Every item comes through :meth:`write_input` (counted; copied while exporting)."""

    def write_input(self, item: ReplayItem) -> None:
        if item.msg is not None:
            self.frames += 1
            if self.exporter is not None:
                self.exporter.write_input(item)
        self.samples += len(item.samples)

    def write(self, estimate: Estimate) -> None:
        self.predictions += 1
        self.buffer.write(estimate)
        if self.exporter is not None:
            self.exporter.write(estimate)
        if self.publisher is not None:
            self.publisher.write(estimate)

    # --- export ------------------------------------------------------------------------------
    def _next_export_path(self) -> Path:
        given = self.export_path
        if given is None:
            return timestamped_export_path()
        if not self.exports:
            return given
        return given.with_name(f"{given.stem}-{len(self.exports) + 1}{given.suffix}")

    def _apply_export(self) -> None:
        if self._export_wanted and self.exporter is None:
            path = self._next_export_path()
            try:
                self.exporter = self._make_exporter(
                    path,
                    source="uav-energy live (dashboard)",
                    copy_input=self.copy_input_to_export,
                    metadata=self.export_metadata,
                )
            except (OSError, UavEnergyError) as err:
                self.problem = f"cannot export to {path}: {err}"
                self._export_wanted = False
                return
            self.exporting_to = path
            self.exports.append(path)
            self.problem = None
            self._publish_link(force=True)
        elif not self._export_wanted and self.exporter is not None:
            self._close_export()
            self._publish_link(force=True)

    def _close_export(self) -> None:
        if self.exporter is not None:
            self.exporter.finish()
            self.exporter = None
            self.exporting_to = None

    # --- link figures ------------------------------------------------------------------------
    def _publish_link(self, force: bool = False) -> None:
        now = self._clock()
        if not force and now - self._last_link < LINK_PERIOD_S:
            return
        self._last_link = now
        if now - self._rate_t >= RATE_WINDOW_S:
            self._rate = (self.frames - self._rate_frames) / (now - self._rate_t)
            self._rate_t, self._rate_frames = now, self.frames
        src = self.source
        link_stats = getattr(src.link, "stats", None)
        stats = src.stats
        self.buffer.set_link(
            LinkInfo(
                kind="live",
                description=self.description,
                messages_per_s=self._rate,
                frames=self.frames,
                bad_data=getattr(link_stats, "bad_data", 0),
                bad_signature=getattr(link_stats, "bad_signature", 0),
                reconnects=getattr(stats, "reconnects", 0),
                seconds_since_last_frame=src.seconds_since_last_frame(),
                mission_downloaded=bool(getattr(stats, "mission_downloads", 0)),
                mission_error=getattr(stats, "mission_error", None),
                exporting_to=None if self.exporting_to is None else str(self.exporting_to),
                exported=0 if self.exporter is None else self.exporter.predictions,
                problem=self.problem,
            )
        )
