"""One log, one task: import (into a folder of the task's own), replay through the monitor
headless (:func:`uav_energy.pipeline.replay_log`, the replay command's one loop), with
``--calibrate`` a calibration of the log alone, then its row.

:func:`process_log` never raises for a log: whatever goes wrong becomes an error row with
the one-line message the command line would print, and the batch goes on. It runs the
same in a Dask worker and in the calling process (``--workers 0``)."""

from __future__ import annotations

import os
import socket
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from uav_energy import __version__
from uav_energy.errors import UavEnergyError, one_line
from uav_energy.estimator.config import MonitorConfig
from uav_energy.fleet import remote
from uav_energy.fleet.inputs import LogInput
from uav_energy.fleet.schema import FlightRow
from uav_energy.fleet.summary_row import (
    PackFigures,
    pack_from_calibration,
    pack_from_health,
    pack_not_found,
)
from uav_energy.model.params import VehicleParams


@dataclass(frozen=True)
class BatchSettings:
    """What every task of a batch shares (sent to each worker with its task)."""

    make_config: Callable[[str | None], MonitorConfig]
    """The replay command's configuration of the monitor, given the mission a log names."""
    vehicle: VehicleParams
    """The profile the monitor starts from (and the base of a calibration)."""
    calibrate: bool = False
    run_id: str = ""


def worker_name() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def message_of(err: UavEnergyError) -> str:
    """The CLI's wording of an error (without its ``uav-energy: error:`` prefix)."""
    hint = f" (hint: {err.hint})" if err.hint else ""
    return one_line(f"{err}{hint}")


def log_kind(path: str | Path) -> str:
    """mcap, ulog, dataflash, tlog, betaflight; unknown when the file is none of them."""
    from uav_energy.importers import detect_format
    from uav_energy.pipeline import is_mcap

    try:
        if is_mcap(Path(path)):
            return "mcap"
        return detect_format(path)[0]
    except (UavEnergyError, OSError):
        return "unknown"


def _named(text: str, temporary: Path, source: str) -> str:
    """A message about the task's own import names the file the user gave."""
    return one_line(text.replace(str(temporary), source))


def process_log(log: LogInput, settings: BatchSettings, stop: Any = None) -> FlightRow | None:
    """The row of ``log`` (never raises for the log's sake); None when ``stop`` was set
    during its replay (an interrupted log has no row: a resumed batch does it again)."""
    started = time.perf_counter()
    base: dict[str, Any] = {
        "source": log.path,
        "sha256": log.sha256,
        "log_kind": "unknown",
        "uav_energy_version": __version__,
        "profile": settings.vehicle.name,
        "calibrated": settings.calibrate,
        "run_id": settings.run_id,
        "worker": worker_name(),
    }

    def finish(**fields: Any) -> FlightRow:
        return FlightRow(
            **base,
            **fields,
            processed_at=datetime.now(UTC),
            task_wall_s=time.perf_counter() - started,
        )

    def error(message: str) -> FlightRow:
        return finish(status="error", error=one_line(message))

    if log.read_error is not None:
        return error(log.read_error)
    try:
        with tempfile.TemporaryDirectory(prefix="uav-energy-batch-") as work:
            local = remote.fetch(log.path, Path(work)) if remote.is_url(log.path) else None
            base["log_kind"] = log_kind(local or log.path)
            fields = _replay(log.path, local, Path(work), settings, stop)
    except UavEnergyError as err:
        return error(message_of(err))
    except MemoryError:
        return error(f"{log.path}: out of memory reading the log")
    except Exception as err:  # a bug must not end the batch: the row says what it was
        return error(
            f"{log.path}: internal error ({type(err).__name__}: {err}); please report it "
            "with the log"
        )
    if fields is None:
        return None
    problem = fields.pop("error", None)
    if problem is not None:
        return error(problem)
    return finish(status="ok", **fields)


def _replay(
    path: str, local: Path | None, work: Path, settings: BatchSettings, stop: Any
) -> dict[str, Any] | None:
    """The row's figures of the log at ``path`` (``local``: its copy, for a URL)."""
    try:
        return _replay_file(path, local or Path(path), work, settings, stop)
    except UavEnergyError as err:
        if local is None:
            raise
        raise _renamed(err, local, path) from None


def _replay_file(
    path: str, file: Path, work: Path, settings: BatchSettings, stop: Any
) -> dict[str, Any] | None:
    from uav_energy.estimator.monitor import EnergyMonitor
    from uav_energy.fleet.summary_row import row_fields
    from uav_energy.logfile.reader import LogReader
    from uav_energy.pipeline import open_log, replay_log

    mcap_path, _ = open_log(file, work)
    try:
        with LogReader(mcap_path) as r:
            mission_name = r.summary().metadata.get("mission")
        config = settings.make_config(mission_name)
        monitor = EnergyMonitor(config)
        summary = replay_log(mcap_path, config, monitor=monitor, stop=stop)
    except UavEnergyError as err:
        raise _renamed(err, mcap_path, path) from None
    if summary.interrupted:
        return None
    for reason in (summary.problem, summary.nothing_done):
        if reason:
            return {"error": _named(_named(reason, mcap_path, path), file, path)}
    if settings.calibrate:
        pack = _calibrate(mcap_path, path, settings.vehicle)
    else:
        pack = _pack_health(mcap_path, path, config)
    return row_fields(summary, followed_system_id=monitor.system_id, pack=pack)


def _renamed(err: UavEnergyError, temporary: Path, source: str) -> UavEnergyError:
    err.args = (_named(str(err), temporary, source), *err.args[1:])
    return err


def _calibrate(mcap_path: Path, source: str, vehicle: VehicleParams) -> PackFigures:
    """The pack as the calibration of this log alone found it, or why it could not."""
    from uav_energy.calibration.calibrate import calibrate_logs

    try:
        return pack_from_calibration(calibrate_logs([mcap_path], vehicle))
    except UavEnergyError as err:
        why = f"refused the log: {_named(message_of(err), mcap_path, source)}"
        return pack_not_found("calibration", why)


def _pack_health(mcap_path: Path, source: str, config: MonitorConfig) -> PackFigures:
    """The pack health of this log (:mod:`uav_energy.fleet.pack_health`), or why not."""
    from uav_energy.fleet.pack_health import estimate_pack_health

    try:
        return pack_from_health(estimate_pack_health(mcap_path, config))
    except UavEnergyError as err:
        return pack_not_found("pack health", _named(message_of(err), mcap_path, source))
