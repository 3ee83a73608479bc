"""Source -> decode -> monitor -> sinks, for replays (headless or behind the dashboard).

``replay_log`` drives a :class:`ReplaySource` through an :class:`EnergyMonitor`, hands each
prediction to the sinks, and returns a :class:`RunSummary`: what was read, what the monitor
predicted against what happened (where the log knows), and model-vs-measured error.
"""

from __future__ import annotations

import atexit
import math
import shutil
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from uav_energy import flight_figures, not_available
from uav_energy.errors import InputError, LogFormatError
from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.estimate import Estimate
from uav_energy.estimator.forecast import NO_MODEL_CURRENT
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.gc_policy import fewer_collections
from uav_energy.importers.report import recorded_findings
from uav_energy.ingest import READ_BATCH, InputCopy, ReadAhead, RunCounts, live_batches, run
from uav_energy.log_identity import IDENTITY_PARAMS
from uav_energy.logfile import format as fmt
from uav_energy.mavlink.decode import Decoder
from uav_energy.sim.truth_topic import recorded_truth
from uav_energy.sinks.base import Sink
from uav_energy.sinks.export import PredictionExporter
from uav_energy.sinks.phase_tally import PhaseTally
from uav_energy.sources.factory import ReplaySpec, open_replay
from uav_energy.sources.replay import ReplayItem, ReplaySource

if TYPE_CHECKING:
    from uav_energy.importers.field_map import FieldMap

CHECKPOINTS = (0.2, 0.5, 0.8)
MODEL_FIELDS = (
    "consumed_model_as",
    "consumed_error_as",
    "state_of_charge",
    "available_charge_as",
    "bound_charge_as",
    "battery_current_a",
    "load_current_a",
    "current_error_a",
)
"""A prediction's fields that come from the model current: unknown without rotor speeds."""


@dataclass
class RunSummary:
    source: str
    frames: int = 0
    samples: int = 0
    predictions: int = 0
    log_duration_s: float = 0.0
    consumed_model_as: float | None = 0.0
    """None when the log has neither rotor speeds nor a measured current (no load)."""
    consumed_measured_as: float | None = None
    consumed_error_as: float | None = None
    current_error_mean_a: float | None = None
    current_error_max_abs_a: float | None = None
    truth_empty_time_s: float | None = None
    """Seconds since the log's start: the log's metadata (the bundled logs), else the
    /truth/summary of a log the simulator recorded; None for a real vehicle's log."""
    truth_profile: dict[str, Any] | None = None
    """The vehicle the simulator flew, as profile keys (/truth/summary vehicle_profile)."""
    monitor_empty_time_s: float | None = None
    predicted_end_at: dict[str, float | None] = field(default_factory=dict)
    """Predicted total flight time (s since start) at 20/50/80 % of the log."""
    predicted_end_error_pct: dict[str, float | None] = field(default_factory=dict)
    checkpoints_s: dict[str, float] = field(default_factory=dict)
    """When each of ``predicted_end_at`` is taken (s since start): that fraction of the
    truth's flight time, else of the log."""
    max_abs_error_pct_after_20pct: float | None = None
    last: dict[str, Any] = field(default_factory=dict)
    alerts: list[dict[str, Any]] = field(default_factory=list)
    rejects: dict[str, int] = field(default_factory=dict)
    problem: str | None = None
    imported_from: str | None = None
    warm_up_s: float = 0.0
    """With a start into the log: the seconds before it that were run through the monitor
    (no predictions kept or exported), so the window starts from the vehicle's state there."""
    verdict_note: str | None = None
    """Why there is no mission verdict (feasible / margin), when there is none."""
    nothing_done: str | None = None
    """Why the run produced no prediction at all (the command then exits non-zero)."""
    interrupted: bool = False
    """Stopped by a signal (Ctrl-C, SIGTERM) before the end of the log."""
    load_source: str = "none"
    """The rung the load came from at the end (:mod:`uav_energy.estimator.load_source`)."""
    vehicle_low_s: float | None = None
    """When the vehicle itself reported its battery low (its failsafe; s since start)."""
    reserve_predicted: dict[str, dict[str, float | None]] = field(default_factory=dict)
    """The monitor's predicted time of the reserve at 20/50/80% of ``vehicle_low_s``."""
    import_warnings: list[str] = field(default_factory=list)
    """What the import warned of (a current sensor's unusual scale, a fallback time base)."""
    window_end_s: float | None = None
    """``--end``: the replay stopped here (the figures are of the window, not the log)."""
    import_problems: list[str] = field(default_factory=list)
    """Damage the import found in the source log (the replay covers what was read)."""
    reserve: dict[str, Any] = field(default_factory=dict)
    """The reserve per pack (``as``), where it came from (``origin``) and the vehicle's
    failsafe parameters seen in the log (``failsafe``)."""
    not_available: dict[str, str] = field(default_factory=dict)
    """Each figure that is None, and why (:mod:`uav_energy.not_available`)."""
    load_note: str = ""
    """How that rung read the log (the motor outputs and their range, for the commands)."""
    model_fit: dict[str, Any] | None = None
    """What the monitor learnt of the vehicle (the last /energy/model), None with --adapt
    off."""
    # the flight's figures (:mod:`uav_energy.flight_figures`; docs/phases.md)
    start_time_utc: str | None = None
    """The log's first message on the log's own clock (ISO 8601 UTC); None without one."""
    start_time_from: str = ""
    airborne_s: float | None = None
    airborne_from: str = ""
    """How the airborne time was told from the time on the ground."""
    distance_m: float | None = None
    """Horizontal path length while airborne (the horizontal speed integrated)."""
    energy_j: float | None = None
    """Measured: the packs' current x voltage while airborne."""
    charge_as: float | None = None
    model_energy_j: float | None = None
    model_charge_as: float | None = None
    ended_landed: bool = False
    """The log ends landed and disarmed after its airborne time."""
    phases: dict[str, dict[str, float | None]] | None = None
    """hover / cruise / climb / descent: time_s, energy_j, charge_as, mean_current_a,
    mean_power_w, model_energy_j, model_charge_as."""
    vehicle: dict[str, Any] = field(default_factory=dict)
    """The vehicle's identity as the log states it, and its cells, pole pairs and motors
    ({"value", "origin"})."""


def is_mcap(path: Path) -> bool:
    with open(path, "rb") as f:
        return f.read(8) == fmt.MCAP_MAGIC


def open_log(
    path: str | Path,
    work_dir: Path | None = None,
    *,
    flight: int | None = None,
    field_map: FieldMap | Path | None = None,
) -> tuple[Path, str | None]:
    """The MCAP to replay: the file itself, or an import of it (.tlog, .bin, .ulg, .bbl;
    ``flight``: one of the flights of a Betaflight blackbox file, None the longest;
    ``field_map``: a ULog's own topics, :mod:`uav_energy.importers.field_map`)."""
    p = Path(path)
    if not p.exists():
        raise InputError(f"{p}: no such file", hint="give a .mcap, .tlog, .bin, .ulg or .bbl log")
    if p.is_dir():
        raise InputError(f"{p} is a directory, not a log file")
    if p.stat().st_size == 0:
        raise InputError(f"{p}: the file is empty")
    if is_mcap(p):
        if flight not in (None, 1):
            raise InputError(
                f"{p}: there is no flight {flight}: an MCAP log holds one flight",
                hint="--flight picks one of the flights of a Betaflight blackbox file",
            )
        if field_map is not None:
            raise InputError(
                f"{p}: an MCAP log is read as it is: a field map reads the topics of a ULog "
                "being imported",
                hint="give --field-map with the .ulg, not with its MCAP import",
            )
        return p, None
    from uav_energy.importers import import_log

    if work_dir is None:
        work_dir = Path(tempfile.mkdtemp(prefix="uav-energy-"))
        atexit.register(shutil.rmtree, work_dir, ignore_errors=True)  # the import is ours to remove
    out = work_dir / (p.stem + ".mcap")
    report = import_log(p, out, flight=flight, field_map=field_map)
    return out, report.format


def replay_log(
    path: str | Path,
    config: MonitorConfig,
    *,
    speed: float = 0.0,
    start_s: float | None = None,
    end_s: float | None = None,
    exporter: PredictionExporter | None = None,
    progress: Callable[[float], None] | None = None,
    sinks: Sequence[Sink] = (),
    monitor: EnergyMonitor | None = None,
    stop: Any = None,
) -> RunSummary:
    """Replay a log through the monitor (:func:`uav_energy.ingest.run`) into ``exporter``
    and ``sinks``; what was read and predicted against what happened, as a summary."""
    mcap_path, imported = open_log(path)
    mon = monitor or EnergyMonitor(config)
    decoder = Decoder(pole_pairs=config.pole_pairs)
    src = open_replay(
        ReplaySpec(mcap_path, config.pole_pairs, start_s, end_s, speed),
        decoder=decoder,
        stop=stop,
        name=str(path),
    )
    summary = RunSummary(source=str(path), imported_from=imported)
    if "import_format" in src.summary.metadata:
        summary.import_problems, summary.import_warnings = recorded_findings(mcap_path)
    summary.truth_empty_time_s = _seconds_or_none(src.summary.metadata.get("truth_empty_time_s"))
    t0 = src.summary.start_log_time_ns or 0
    truth = recorded_truth(mcap_path, src.summary)
    if truth is not None:
        summary.truth_profile = truth.vehicle_profile
        if summary.truth_empty_time_s is None and truth.empty_time_s is not None:
            boot_s = 0.0 if truth.start_unix_ns is None else (truth.start_unix_ns - t0) / 1e9
            summary.truth_empty_time_s = truth.empty_time_s + boot_s
    t1 = src.summary.end_log_time_ns or t0
    span = max(t1 - t0, 1)
    summary.log_duration_s = span / 1e9
    horizon = (
        summary.truth_empty_time_s
        if summary.truth_empty_time_s is not None
        else summary.log_duration_s
    )
    tracker = _CheckpointTracker(horizon, summary.truth_empty_time_s, start_s or 0.0, t0)
    if start_s:
        # the window starts mid-flight: bring the monitor to the vehicle's state there
        copy_warm = exporter.write_input if exporter is not None and exporter.copy_input else None
        warm_up(mcap_path, decoder, mon, start_s, progress, copy=copy_warm)
        summary.warm_up_s = start_s
    # as fast as possible, frames are read and decoded a batch at a time, then estimated;
    # a paced replay hands on every frame as it is due. ``stop`` is looked at between
    # batches: every frame read (and counted by the decoder) is replayed
    read_ahead = ReadAhead(
        src, READ_BATCH if speed <= 0 else 1, stop, progress=progress, t0_ns=t0, span_ns=span
    )
    batches = iter(read_ahead)
    tally = PhaseTally(mon.vehicle.battery.nominal_voltage_v, mon.system_id, IDENTITY_PARAMS)
    all_sinks: list[Sink] = [
        tracker,
        tally,
        *([exporter] if exporter is not None else []),
        *sinks,
    ]
    counts = RunCounts()
    try:
        with fewer_collections():
            run(batches, mon, all_sinks, counts=counts)
        if read_ahead.interrupted:
            summary.problem = "interrupted: replayed up to the signal"
            summary.interrupted = True
    except LogFormatError as err:
        summary.problem = str(err)
    finally:
        batches.close()
        src.close()
        summary.frames, summary.samples = counts.frames, counts.samples
        summary.predictions = counts.estimates
    if progress is not None and summary.problem is None:
        progress(1.0)  # a replay that stopped early leaves its bar where it stopped
    _finish_summary(summary, mon, tracker, decoder, src)
    topics = [t.topic for t in src.summary.topics if t.message_count]
    summary.nothing_done = _nothing_done(summary, mon, start_s, end_s, topics)
    if end_s is not None:
        summary.window_end_s = end_s
        summary.not_available = not_available.reasons(summary)
    flight_figures.fill(summary, tally, mon, mcap_path, src, topics)
    return summary


def _seconds_or_none(text: object) -> float | None:
    """A time from the log's metadata, or None when it is missing or not a number."""
    try:
        value = float(text)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


def warm_up(
    mcap_path: str | Path,
    decoder: Decoder,
    mon: EnergyMonitor,
    start_s: float,
    progress: Callable[[float], None] | None = None,
    copy: Callable[[ReplayItem], None] | None = None,
) -> None:
    """Run the log's first ``start_s`` through the monitor as fast as possible, so a
    window that starts mid-flight starts from the vehicle's state there (the packs
    drained, the mission flown so far); its predictions are dropped (the window's sinks
    see none of them). ``progress`` gets the fraction of the whole log; ``copy`` each item
    (an export that copies its input holds what the monitor saw, the warm-up included, so
    its replay with the same start gives the same predictions)."""
    warm = open_replay(ReplaySpec(Path(mcap_path), end_s=start_s), decoder=decoder)
    t0 = warm.summary.start_log_time_ns or 0
    span = max(int(warm.duration_s * 1e9), 1)
    batches = ReadAhead(warm, READ_BATCH, progress=progress, t0_ns=t0, span_ns=span)
    try:
        run(batches, mon, [InputCopy(copy)] if copy is not None else [])
    finally:
        warm.close()


def _s(seconds: float) -> str:
    """Seconds as a user typed them: 100.0001, 300, 603.6."""
    return f"{seconds:.6f}".rstrip("0").rstrip(".")


def _nothing_done(
    summary: RunSummary,
    mon: EnergyMonitor,
    start_s: float | None,
    end_s: float | None,
    topics: list[str],
) -> str | None:
    """Why a replay gave no prediction (None when it gave some)."""
    if summary.predictions:
        return None
    if summary.problem is not None:
        return None  # the problem says it
    if not any(t.startswith("/mavlink/") for t in topics):
        exported = any(t.startswith("/energy/") for t in topics)
        return "the log holds no MAVLink messages" + (
            " (it is an export of predictions: replay the log they were made from)"
            if exported
            else f" (its topics: {', '.join(topics) or 'none'})"
        )
    if not summary.frames:
        a = start_s or 0.0
        b = summary.log_duration_s if end_s is None else min(end_s, summary.log_duration_s)
        return f"the log has no messages between {_s(a)} s and {_s(b)} s"
    others = mon.counters.other_systems
    if not mon.counters.samples and others:
        which = ", ".join(str(k) for k in sorted(others))
        return f"no messages from system {mon.system_id}; the log has systems {which}"
    return (
        f"{summary.frames} messages, but none the monitor uses (rotor speeds, battery, "
        "position, mission, heartbeat): no prediction was made"
    )


class _CheckpointTracker:
    """Predicted-vs-actual figures kept online (constant memory, whatever the log length)."""

    def __init__(
        self, horizon_s: float, truth_s: float | None, window_start_s: float = 0.0, t0_ns: int = 0
    ) -> None:
        self.truth = truth_s
        self.t0_ns = t0_ns
        self.at = {f"{int(f * 100)}%": f * horizon_s for f in CHECKPOINTS}
        # a checkpoint before the replayed window has no prediction of its own
        self.values: dict[str, float | None] = {
            k: None for k, at in self.at.items() if at < window_start_s
        }
        self.max_err_pct: float | None = None
        self.reserve_ends: list[tuple[float, float | None]] = []
        """(t, predicted time the reserve is reached), at most one a second: judged at the
        end against the vehicle's own low-battery report, whose time is known only then."""

    def write(self, e: Estimate) -> None:
        """The sink protocol: one estimate's predicted flight end."""
        p = e.prediction
        t_s = (p.time_ns - self.t0_ns) / 1e9
        self.add(t_s, p.predicted_flight_end_s)
        ends = self.reserve_ends
        if not ends or t_s >= ends[-1][0] + 1.0:
            r = p.remaining_flight_time_to_reserve_s
            ends.append((t_s, None if r is None else p.elapsed_s + r))

    def reserve_judged(self, event_s: float) -> dict[str, dict[str, float | None]]:
        """The predicted time of the reserve at 20/50/80% of the time before the vehicle's
        low-battery report at ``event_s``, and its error in % of ``event_s``."""
        out: dict[str, dict[str, float | None]] = {}
        for f in CHECKPOINTS:
            at = f * event_s
            before = [end for t, end in self.reserve_ends if t <= at]
            value = before[-1] if before else None
            out[f"{int(f * 100)}%"] = {
                "at_s": at,
                "predicted_s": value,
                "error_pct": None if value is None else 100.0 * (value - event_s) / event_s,
            }
        return out

    def add(self, t_s: float, end_s: float | None) -> None:
        for key, at in self.at.items():
            if key not in self.values and t_s >= at:
                self.values[key] = end_s
        truth = self.truth
        if truth is not None and end_s is not None and 0.2 * truth <= t_s <= truth:
            err = abs(end_s - truth) / truth * 100
            self.max_err_pct = err if self.max_err_pct is None else max(self.max_err_pct, err)


def _finish_summary(
    summary: RunSummary,
    mon: EnergyMonitor,
    tracker: _CheckpointTracker,
    decoder: Decoder,
    src: ReplaySource,
) -> None:
    summary.consumed_model_as = mon.consumed_model_as
    no_model = mon.load_source == "none"
    summary.load_source = mon.load_source
    summary.reserve = {
        "as": mon.reserve_as,
        "origin": mon.reserve.origin(
            mon.vehicle.battery.splitting_factor, mon.vehicle.battery.capacity_as
        ),
        "failsafe": dict(mon.reserve.thresholds),
    }
    notes = []
    if mon.config.rotor_source != "auto":
        notes.append(f"as asked (--rotor-source {mon.config.rotor_source})")
    elif mon.load_source == "current only":
        notes.append("the log has no rotor speeds, motor commands or accelerometer")
    if mon.load_source == "motor commands":
        notes.append(mon.commands.describe())
    priced = mon.forecaster.priced
    if mon.load_source == "current only" and priced and priced.cost and priced.note:
        notes.append(f"the mission {priced.note} (its last price)")
    summary.load_note = "; ".join(notes)
    if no_model:
        summary.verdict_note = NO_MODEL_CURRENT
    elif mon.route.mission is None:
        summary.verdict_note = (
            mon.route.note or "no mission (give --mission, or a log that holds its mission)"
        )
    last = mon.latest
    if last is not None:
        summary.consumed_measured_as = last.consumed_measured_as
        summary.consumed_error_as = last.consumed_error_as
        summary.last = {k: v for k, v in last.export_dict().items() if not isinstance(v, list)}
    if no_model:  # no model current: its charge, state and errors are not known, not 0
        summary.consumed_model_as = None
        summary.consumed_error_as = None
        for key in MODEL_FIELDS:
            if key in summary.last:
                summary.last[key] = None
    if mon.adaptation.on:
        summary.model_fit = mon.model_fit().as_dict()
    if mon.current_error.count:
        summary.current_error_mean_a = mon.current_error.mean
        summary.current_error_max_abs_a = mon.current_error.max_abs
    empty = [a for a in mon.alerts if a.kind == "empty"]
    summary.monitor_empty_time_s = empty[0].elapsed_s if empty else None
    truth = summary.truth_empty_time_s
    for key in tracker.at:
        val = tracker.values.get(key)
        summary.predicted_end_at[key] = val
        summary.predicted_end_error_pct[key] = (
            None if (val is None or truth is None) else 100.0 * (val - truth) / truth
        )
    summary.max_abs_error_pct_after_20pct = tracker.max_err_pct
    if mon.vehicle_low_s is not None:
        summary.vehicle_low_s = mon.vehicle_low_s
        summary.reserve_predicted = tracker.reserve_judged(mon.vehicle_low_s)
    summary.checkpoints_s = dict(tracker.at)
    summary.alerts = [
        {"elapsed_s": a.elapsed_s, "kind": a.kind, "severity": a.severity, "message": a.message}
        for a in mon.alerts
    ]
    rejects: dict[str, int] = {}
    rejects.update({f"decode {k}": v for k, v in decoder.rejects.items()})
    rejects.update({f"frame {k}": v for k, v in src.parser.rejects.items()})
    rejects.update({f"monitor {k}": v for k, v in mon.counters.reasons.items()})
    rejects.update({f"mission: {k}": v for k, v in mon.route.rejects.items()})
    if mon.counters.foreign_system:
        rejects["monitor: other system ids"] = mon.counters.foreign_system
    summary.rejects = rejects
    summary.not_available = not_available.reasons(summary)


@dataclass
class LiveSummary:
    frames: int = 0
    samples: int = 0
    predictions: int = 0
    stale_predictions: int = 0
    wall_time_s: float = 0.0
    mission_downloaded: bool = False
    mission_error: str | None = None
    last: dict[str, Any] = field(default_factory=dict)
    alerts: list[dict[str, Any]] = field(default_factory=list)
    rejects: dict[str, int] = field(default_factory=dict)
    link: dict[str, Any] = field(default_factory=dict)


def run_live(
    source: Any,
    monitor: EnergyMonitor,
    *,
    exporter: PredictionExporter | None = None,
    publisher: Any = None,
    duration_s: float | None = None,
    stop: Any = None,
    sinks: Sequence[Sink] = (),
    idle_sleep_s: float = 0.005,
    idle_predictions: bool = True,
    on_wait: Callable[[float], None] | None = None,
) -> LiveSummary:
    """Drive a :class:`LiveSource` until ``duration_s`` (wall) or ``stop`` is set, through
    :func:`uav_energy.ingest.run` into ``exporter``, ``publisher`` and ``sinks``.

    With ``idle_predictions``, a silent link still gets predictions on the vehicle clock
    (so staleness shows); those are not in the stream, so a replay cannot repeat them.
    ``on_wait(seconds)`` is called on every idle turn until a vehicle's heartbeat arrives
    (the wall seconds waited so far), so a caller can say that nothing has come yet.
    """
    import time
    from dataclasses import asdict

    summary = LiveSummary()
    wall0 = time.monotonic()
    all_sinks = [s for s in (exporter, publisher) if s is not None] + list(sinks)
    batches = live_batches(
        source,
        stop=stop,
        duration_s=duration_s,
        idle_sleep_s=idle_sleep_s,
        quiet=idle_predictions,
        on_wait=on_wait,
    )
    with fewer_collections():  # the receiver thread must not wait on long scans
        counts = run(batches, monitor, all_sinks)
    summary.frames, summary.samples = counts.frames, counts.samples
    summary.predictions = counts.estimates + counts.quiet_estimates
    summary.stale_predictions = counts.quiet_estimates
    summary.wall_time_s = time.monotonic() - wall0
    summary.mission_downloaded = bool(source.stats.mission_downloads)
    summary.mission_error = source.stats.mission_error
    if monitor.latest is not None:
        summary.last = {
            k: v for k, v in monitor.latest.export_dict().items() if not isinstance(v, list)
        }
    summary.alerts = [
        {"elapsed_s": a.elapsed_s, "kind": a.kind, "message": a.message} for a in monitor.alerts
    ]
    summary.rejects = {
        **{f"decode {k}": v for k, v in source.decoder.rejects.items()},
        **{f"monitor {k}": v for k, v in monitor.counters.reasons.items()},
    }
    if hasattr(source.link, "count_os_drops"):
        source.link.count_os_drops()
    summary.link = asdict(source.link.stats)
    return summary
