"""The garbage collector's settings while the monitor runs (replay or live)."""

from __future__ import annotations

import gc
import threading
from collections.abc import Iterator
from contextlib import contextmanager

_GC_LOCK = threading.Lock()
_gc_users = 0
_gc_saved: tuple[tuple[int, int, int], bool] | None = None


@contextmanager
def fewer_collections() -> Iterator[None]:
    """A replay or a live run makes and drops a handful of objects per sample; almost all
    are freed by reference counting, yet each 700 of them start a young-generation
    collection, and every tenth of those a scan of the older objects (the dialect's
    classes, numpy, a dashboard's widgets...), with the interpreter held throughout: in a
    big process a full scan took 0.25 s, time in which a live link's receiver thread
    cannot empty the socket. During the run, what exists when it starts is frozen out of
    the scans (gc.freeze) and collections start every 20,000 objects. Cyclic garbage is
    still collected; memory stays flat (tools/bench_pipeline.py measures it). The
    outermost of overlapping runs (threads) restores the settings; nothing changes where
    the caller disabled collection or froze objects itself (it would be unfrozen with
    ours)."""
    global _gc_users, _gc_saved
    with _GC_LOCK:
        if _gc_users == 0:
            thresholds = gc.get_threshold()
            if gc.isenabled() and thresholds[0] > 0:
                froze = gc.get_freeze_count() == 0
                if froze:
                    gc.freeze()
                gc.set_threshold(max(thresholds[0], 20_000), thresholds[1], thresholds[2])
                _gc_saved = (thresholds, froze)
            else:
                _gc_saved = None
        _gc_users += 1
    try:
        yield
    finally:
        with _GC_LOCK:
            _gc_users -= 1
            if _gc_users == 0 and _gc_saved is not None:
                thresholds, froze = _gc_saved
                gc.set_threshold(*thresholds)
                if froze:
                    gc.unfreeze()
                _gc_saved = None
