"""Where the tasks run: Dask's distributed engine, or the calling process.

:class:`DaskEngine` is one ``distributed.Client``, on a ``LocalCluster`` of worker
processes on loopback (one thread each: the work is pure Python and holds the GIL; no
dashboard) or on a running scheduler (``--scheduler tcp://HOST:PORT``). The tasks go out
with ``client.map`` and come back with ``as_completed``, in the order they finish.
:class:`InProcessEngine` runs the same task function one log after the other
(``--workers 0``: no Dask, the reference the engine's rows are compared with).

Both yield one row per log, or None for a log interrupted by the stop event (it has no
row). A stop cancels what has not finished; what has finished is yielded first.
"""

from __future__ import annotations

import logging
import signal
import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import Any

from uav_energy.errors import InputError, one_line
from uav_energy.fleet.inputs import LogInput
from uav_energy.fleet.schema import FlightRow
from uav_energy.fleet.tasks import BatchSettings, log_kind, process_log, worker_name

POLL_S = 0.1
"""How often the engine's loop looks at the stop event while every task is running."""


class InProcessEngine:
    name = "in-process"
    workers = 1

    def __enter__(self) -> InProcessEngine:
        return self

    def __exit__(self, *_: object) -> None:
        return None

    def results(
        self, logs: Sequence[LogInput], settings: BatchSettings, stop: threading.Event
    ) -> Iterator[FlightRow | None]:
        for log in logs:
            if stop.is_set():
                return
            yield process_log(log, settings, stop)


def _engine_failure(log: LogInput, settings: BatchSettings, exc: BaseException) -> FlightRow:
    """The row of a task the engine could not run (its worker died, say): an error row,
    so the batch goes on and a resumed one tries the log again."""
    from datetime import UTC, datetime

    from uav_energy import __version__

    what = type(exc).__name__
    if what == "KilledWorker":
        why = "the worker running it died each time it was tried (out of memory? a crash?)"
    else:
        why = f"the engine could not run it ({what}: {exc})"
    return FlightRow(
        source=log.path,
        sha256=log.sha256,
        log_kind=log_kind(log.path),
        status="error",
        error=one_line(f"{log.path}: {why}"),
        uav_energy_version=__version__,
        profile=settings.vehicle.name,
        calibrated=settings.calibrate,
        run_id=settings.run_id,
        processed_at=datetime.now(UTC),
        worker=worker_name(),
    )


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity, else the machine's count)."""
    import os

    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except (AttributeError, OSError):  # not on every platform
        return os.cpu_count() or 1


def check_scheduler(address: str) -> None:
    """A tcp:// scheduler that refuses connections is said at once (the client would try
    for its whole timeout); other protocols are left to the client."""
    import socket
    from urllib.parse import urlsplit

    parts = urlsplit(address if "://" in address else f"tcp://{address}")
    if parts.scheme != "tcp":
        return
    try:
        host, port = parts.hostname, parts.port
    except ValueError:
        host, port = None, None
    if not host or port is None:
        raise InputError(
            f"--scheduler {address}: not an address",
            hint="give tcp://HOST:PORT (e.g. the address `dask scheduler` prints)",
        )
    try:
        socket.create_connection((host, port), timeout=10.0).close()
    except OSError as exc:
        raise InputError(
            f"--scheduler {address}: cannot connect ({exc.strerror or exc})",
            hint="start one with `dask scheduler`, or leave --scheduler out for a local cluster",
        ) from None


@contextmanager
def _workers_ignore_interrupts() -> Iterator[None]:
    """Ctrl-C reaches every process of the terminal's group, the local cluster's workers
    too, which would die with tracebacks: they are started with SIGINT ignored (an ignored
    signal stays ignored in the process started, Python included), and the batch alone
    stops them, cleanly. In the main thread only (signals are set there)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


class DaskEngine:
    """A ``distributed.Client``: a local cluster of ``workers`` processes (None: one per
    core), or the scheduler at ``scheduler``."""

    def __init__(self, workers: int | None = None, scheduler: str | None = None) -> None:
        self.scheduler = scheduler
        self.requested = workers
        self.client: Any = None
        self.cluster: Any = None
        self.name = f"dask scheduler {scheduler}" if scheduler else "dask local cluster"
        self.workers = 0
        self._entered = 0

    def __enter__(self) -> DaskEngine:
        """Start the cluster or connect (once: entered again, the same client)."""

        from distributed import Client, LocalCluster

        self._entered += 1
        if self._entered > 1:
            return self
        if self.scheduler is not None:
            check_scheduler(self.scheduler)
            try:
                self.client = Client(self.scheduler, timeout="10s")
            except (OSError, TimeoutError, ValueError) as exc:
                raise InputError(
                    f"--scheduler {self.scheduler}: cannot connect ({one_line(str(exc))})",
                    hint="start one with `dask scheduler`, or leave --scheduler out for a "
                    "local cluster",
                ) from None
            self.workers = len(self.client.scheduler_info().get("workers", {}))
        else:
            n = self.requested or usable_cores()
            with _workers_ignore_interrupts():
                self.cluster = LocalCluster(
                    n_workers=n,
                    threads_per_worker=1,
                    processes=True,
                    host="127.0.0.1",
                    dashboard_address=None,
                    # its HTTP server (health, metrics) on loopback too, on a free port
                    scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                    silence_logs=logging.ERROR,
                )
            self.client = Client(self.cluster)
            self.workers = n
        return self

    def __exit__(self, *_: object) -> None:
        self._entered -= 1
        if self._entered > 0:
            return
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()
        self.client = self.cluster = None

    def results(
        self, logs: Sequence[LogInput], settings: BatchSettings, stop: threading.Event
    ) -> Iterator[FlightRow | None]:
        from distributed import as_completed

        if not logs:
            return
        shared = self.client.scatter(settings, broadcast=True)
        futures = self.client.map(process_log, list(logs), settings=shared, pure=False)
        which = {f.key: log for f, log in zip(futures, logs, strict=True)}
        done = as_completed(futures, with_results=True, raise_errors=False)

        def ready() -> Iterator[FlightRow | None]:
            for future, result in done.next_batch(block=False):
                if future.status == "finished":
                    yield result
                elif future.status == "error":
                    yield _engine_failure(which[future.key], settings, result[1])
                # cancelled: no row (only when stopping)

        try:
            while not done.is_empty():
                if stop.is_set():
                    yield from ready()  # what finished before the stop is kept
                    return
                if not done.has_ready():
                    stop.wait(POLL_S)
                    continue
                yield from ready()
        finally:
            self.client.cancel([f for f in futures if not f.done()])
