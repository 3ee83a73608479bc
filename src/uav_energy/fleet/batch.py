"""A batch: the logs' tasks through an engine into the table, one row per log.

:func:`run_batch` takes the logs (:mod:`~uav_energy.fleet.inputs`), leaves out those the
table already holds (``--resume``), runs the rest through the engine
(:mod:`~uav_energy.fleet.engine`) and adds each row to the table
(:mod:`~uav_energy.fleet.store`) as it comes; the table is written at the end, and on a
stop with what was done."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from contextlib import nullcontext
from dataclasses import dataclass, field
from typing import Any

from uav_energy.fleet.inputs import Inputs, LogInput
from uav_energy.fleet.store import RowStore
from uav_energy.fleet.tasks import BatchSettings


@dataclass(frozen=True)
class Tally:
    """Where a batch is, for its progress line."""

    done: int
    total: int
    failed: int
    elapsed_s: float

    @property
    def eta_s(self) -> float | None:
        if not self.done or self.done >= self.total:
            return None
        return self.elapsed_s / self.done * (self.total - self.done)


@dataclass(frozen=True)
class BatchOutcome:
    out: str
    engine: str
    workers: int
    logs: int
    """Logs found (after duplicates were left out)."""
    resumed: int
    """Logs the table already held an ok row of (not read again)."""
    done: int
    failed: int
    interrupted: bool
    wall_s: float
    failures: list[dict[str, str]] = field(default_factory=list)
    skipped: dict[str, int] = field(default_factory=dict)
    duplicates: int = 0

    @property
    def not_done(self) -> int:
        return self.logs - self.resumed - self.done

    def as_dict(self) -> dict[str, Any]:
        from dataclasses import asdict

        return {**asdict(self), "not_done": self.not_done}


def run_batch(
    inputs: Inputs,
    settings: BatchSettings,
    engine: Any,
    store: RowStore,
    stop: threading.Event,
    *,
    resume_done: set[str] | None = None,
    on_row: Callable[[Tally], None] | None = None,
) -> BatchOutcome:
    """Run every log of ``inputs`` not in ``resume_done`` (sha256) through ``engine`` (a
    context manager, entered only when there is a log to do) into ``store``."""
    done_before = resume_done or set()
    todo: list[LogInput] = [
        log for log in inputs.logs if log.sha256 is None or log.sha256 not in done_before
    ]
    started = time.monotonic()
    done = failed = 0
    failures: list[dict[str, str]] = []
    if on_row is not None and todo:
        on_row(Tally(0, len(todo), 0, 0.0))
    try:
        with engine if todo else nullcontext():
            for row in engine.results(todo, settings, stop):
                if row is None:  # interrupted in the middle of its log: no row
                    continue
                store.add(row)
                done += 1
                if row.status != "ok":
                    failed += 1
                    failures.append({"source": row.source, "error": row.error or ""})
                if on_row is not None:
                    on_row(Tally(done, len(todo), failed, time.monotonic() - started))
    finally:
        store.flush()  # on every way out: the rows done are in the file
    return BatchOutcome(
        out=str(store.path),
        engine=engine.name if todo else "not started (every log is in the table)",
        workers=engine.workers if todo else 0,
        logs=len(inputs.logs),
        resumed=len(inputs.logs) - len(todo),
        done=done,
        failed=failed,
        interrupted=stop.is_set() and done < len(todo),
        wall_s=time.monotonic() - started,
        failures=failures,
        skipped=dict(inputs.skipped),
        duplicates=inputs.duplicates,
    )
