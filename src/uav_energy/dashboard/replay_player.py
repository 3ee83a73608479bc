"""A log played through the monitor at a chosen speed, with pause and seek.

:meth:`ReplayPlayer.run` is the ingest loop; it runs in the dashboard's worker thread (or
any thread) and never touches the screen: it records each prediction into a
:class:`StateBuffer`. The control methods (``toggle_pause``, ``faster``, ``seek_by``, ...)
may be called from any thread; they set a few guarded attributes and wake the loop.

Pacing is done here, not by :class:`ReplaySource` (which is iterated at speed 0): each item
is due at ``anchor_wall + (item time - anchor time) / speed``, and the anchor is reset when
the speed changes, after a pause and after a seek, so a change applies at once. A seek
forward plays the log as fast as possible up to the target; a seek backward starts the
log over with a fresh monitor (its state depends on the whole history) and does the same.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

from uav_energy.dashboard.config import DashboardConfig
from uav_energy.dashboard.state import LinkInfo, PlaybackInfo, StateBuffer
from uav_energy.errors import LogFormatError
from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.ingest import run
from uav_energy.logfile.reader import LogReader
from uav_energy.mavlink.decode import Decoder
from uav_energy.pipeline import warm_up
from uav_energy.sources.factory import ReplaySpec, open_replay
from uav_energy.sources.replay import ReplayItem, ReplaySource

NS = 1_000_000_000
PUBLISH_PERIOD_S = 0.05
"""How often (wall) the position and link figures are handed to the buffer."""
WAIT_SLICE_S = 0.05
"""Longest uninterrupted sleep: controls take effect within this."""

STOP = "stop"
RESTART = "restart"
END = "end"


class ReplayPlayer:
    def __init__(
        self,
        path: str | Path,
        config: MonitorConfig,
        buffer: StateBuffer,
        *,
        start_s: float | None = None,
        end_s: float | None = None,
        speed: float = 1.0,
        paused: bool = False,
        dashboard: DashboardConfig | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.path = Path(path)
        self.config = config
        self.buffer = buffer
        self.dashboard = dashboard or DashboardConfig()
        self._clock = clock
        with LogReader(self.path) as reader:
            summary = reader.summary()
        self._t0 = summary.start_log_time_ns or 0
        t1 = summary.end_log_time_ns or self._t0
        self.log_duration_s = (t1 - self._t0) / NS
        self.start_s = min(max(start_s or 0.0, 0.0), self.log_duration_s)
        self.end_s = (
            self.log_duration_s
            if end_s is None
            else min(max(end_s, self.start_s), self.log_duration_s)
        )
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._speed = speed if speed > 0 else 1.0
        self._paused = paused
        self._seek: float | None = None
        self._seeking_to: float | None = None
        self._position = self.start_s
        self._finished = False
        self._anchor: tuple[int, float, float] | None = None
        self._problem: str | None = None
        self._last_publish = -1e9
        self.frames = 0
        self.restarts = 0
        self.monitor: EnergyMonitor | None = None
        self._rate: float | None = None
        self._bad = 0
        self._publish(force=True)

    # --- state (any thread) ------------------------------------------------------------------
    @property
    def speed(self) -> float:
        return self._speed

    @property
    def paused(self) -> bool:
        return self._paused

    @property
    def position_s(self) -> float:
        """Seconds since the log's first message of the newest item played."""
        return self._position

    @property
    def seeking_to_s(self) -> float | None:
        with self._lock:
            return self._seek if self._seek is not None else self._seeking_to

    @property
    def finished(self) -> bool:
        return self._finished

    def playback(self) -> PlaybackInfo:
        return PlaybackInfo(
            position_s=self._position,
            start_s=self.start_s,
            end_s=self.end_s,
            speed=self._speed,
            paused=self._paused,
            seeking_to_s=self.seeking_to_s,
            finished=self._finished,
        )

    # --- controls (any thread) ---------------------------------------------------------------
    def _changed(self) -> None:
        self._wake.set()
        self._publish(force=True)

    def toggle_pause(self) -> None:
        with self._lock:
            self._paused = not self._paused
        self._changed()

    def set_speed(self, speed: float) -> None:
        if not speed > 0:
            return
        with self._lock:
            self._speed = speed
        self._changed()

    def faster(self) -> None:
        self.set_speed(self.dashboard.faster(self._speed))

    def slower(self) -> None:
        self.set_speed(self.dashboard.slower(self._speed))

    def seek_to(self, position_s: float) -> None:
        """Go to ``position_s`` (clamped to the replayed window)."""
        target = min(max(position_s, self.start_s), self.end_s)
        with self._lock:
            self._seek = target
        self._changed()

    def seek_by(self, delta_s: float) -> None:
        """Relative to where the replay is going (so repeated presses add up)."""
        base = self.seeking_to_s
        self.seek_to((self._position if base is None else base) + delta_s)

    def seek_start(self) -> None:
        self.seek_to(self.start_s)

    def seek_end(self) -> None:
        self.seek_to(self.end_s)

    def stop(self) -> None:
        self._stop.set()
        self._wake.set()

    # --- the loop (the worker thread) --------------------------------------------------------
    def run(self) -> None:
        """Play until :meth:`stop`; at the end of the log, wait for a seek."""
        while not self._stop.is_set():
            outcome = self._play_once()
            if outcome == STOP:
                break
            if outcome == END:
                self._finished = True
                self._publish(force=True)
                if not self._wait_for_seek():
                    break
                self._finished = False
            self.restarts += 1  # a seek backwards: the log is played again from its start
        self._publish(force=True)

    def _wait_for_seek(self) -> bool:
        """After the end: True when a seek backwards asks for a replay, False on stop."""
        while not self._stop.is_set():
            self._wake.wait(WAIT_SLICE_S)
            self._wake.clear()
            with self._lock:
                seek = self._seek
                if seek is not None and seek >= self._position - 1e-6:
                    self._seek = None  # already there
                    seek = None
            if seek is not None:
                return True
            self._publish(force=True)
        return False

    def _play_once(self) -> str:
        mon = EnergyMonitor(self.config)
        decoder = Decoder(pole_pairs=self.config.pole_pairs)
        src = open_replay(
            ReplaySpec(self.path, self.config.pole_pairs, self.start_s, self.end_s),
            decoder=decoder,
        )
        if self.start_s > 0:
            warm_up(self.path, decoder, mon, self.start_s)  # the vehicle's state at the start
        self.monitor = mon
        self.buffer.reset()
        self._position = self.start_s
        self._anchor = None
        self._problem = None
        self.frames = 0
        outcome = [END]
        try:
            run(self._gated(src, decoder, outcome), mon, [self.buffer])
        except LogFormatError as err:
            self._problem = str(err)
        finally:
            src.close()
        return outcome[0]

    def _gated(
        self, src: ReplaySource, decoder: Decoder, outcome: list[str]
    ) -> Iterator[tuple[ReplayItem]]:
        """The source's items one at a time, each when it is due (seeks, pause, pacing);
        after each has gone through the monitor, the position and the link figures. Ends
        early with ``outcome[0]`` set to STOP or RESTART."""
        rate_pos, rate_frames = self.start_s, 0
        for item in src:
            if self._stop.is_set():
                outcome[0] = STOP
                return
            pos = (item.time_ns - self._t0) / NS
            gate = self._gate(pos, item.time_ns)
            if gate is not None:
                outcome[0] = gate
                return
            self.frames += 1
            yield (item,)
            self._position = pos
            if pos - rate_pos >= 1.0:
                self._rate = (self.frames - rate_frames) / (pos - rate_pos)
                rate_pos, rate_frames = pos, self.frames
            self._bad = sum(src.parser.rejects.values()) + sum(decoder.rejects.values())
            self._publish()

    def _gate(self, pos: float, t_ns: int) -> str | None:
        """Hold the item at ``pos`` until it is due: seeks, pause and pacing. None = play it."""
        while True:
            with self._lock:
                seek = self._seek
                if seek is not None:
                    if seek < pos - 1e-6:
                        return RESTART  # keep the request: the next run fast-forwards to it
                    self._seek = None
                    self._seeking_to = seek
                    self._anchor = None
            if self._seeking_to is not None:
                if pos < self._seeking_to:
                    return None  # fast-forward: no pacing
                self._seeking_to = None
                self._publish(force=True)
            waited = self._pace(t_ns)
            if waited == STOP:
                return STOP
            if waited is None:
                return None
            # a control changed while waiting: look again

    def _pace(self, t_ns: int) -> str | None:
        """Sleep until the item at ``t_ns`` is due; "again" when a seek or pause came in."""
        while True:
            if self._stop.is_set():
                return STOP
            with self._lock:
                seek, paused, speed = self._seek, self._paused, self._speed
            if seek is not None:
                return "again"
            if paused:
                self._anchor = None
                self._wake.wait(WAIT_SLICE_S)
                self._wake.clear()
                continue
            now = self._clock()
            if self._anchor is None or self._anchor[2] != speed:
                self._anchor = (t_ns, now, speed)
                return None
            a_ns, a_wall, _ = self._anchor
            ahead = a_wall + (t_ns - a_ns) / NS / speed - now
            if ahead <= 0:
                return None
            self._wake.wait(min(ahead, WAIT_SLICE_S))
            self._wake.clear()

    def _publish(self, force: bool = False) -> None:
        now = self._clock()
        if not force and now - self._last_publish < PUBLISH_PERIOD_S:
            return
        self._last_publish = now
        self.buffer.set_playback(self.playback())
        self.buffer.set_link(
            LinkInfo(
                kind="replay",
                description=self.path.name,
                messages_per_s=self._rate,
                frames=self.frames,
                bad_data=self._bad,
                problem=self._problem,
            )
        )
