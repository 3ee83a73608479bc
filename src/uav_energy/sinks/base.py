"""The sink protocol: what the one ingest loop (:func:`uav_energy.pipeline.run`) hands its
consumers. A sink gets every :class:`~uav_energy.estimator.estimate.Estimate` through
:meth:`Sink.write`, in order; one that keeps what came in as well (an export copying its
input) has ``write_input``. Sinks are opened and closed by whoever made them, not by the loop:
one that owns a file (the export) is made before the run, so a bad path fails before any
work, and is a context manager, so its file is finished on every exit path, and ``close()``."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

from uav_energy.estimator.estimate import Estimate


@runtime_checkable
class Sink(Protocol):
    def write(self, estimate: Estimate) -> None: ...


class Callback:
    """A sink that calls ``fn(estimate)`` (tests, progress lines, a caller's own figures)."""

    def __init__(self, fn: Callable[[Estimate], Any]) -> None:
        self.fn = fn

    def write(self, estimate: Estimate) -> None:
        self.fn(estimate)
