#!/usr/bin/env python3
"""Benchmark of `uav-energy batch` on Dask: throughput with 1 and 2 workers, and the
engine's own cost per task.

1. Makes (once, cached in --work) --logs short simulator flights (--flight-s each, seeded
   vehicles drawn within +-10% of the profile).
2. For each worker count (a local cluster of processes, one thread each): starts the
   cluster, warms every worker (the project imported), then times the batch of every log
   through the same engine and table as `uav-energy batch` (rows written to Parquet);
   throughput in logs per second, and the ratio of 2 workers to 1 (goal >= 1.8 on 2 cores;
   a machine shared with other work cannot reach it: read it with the load average shown).
   The cluster's start is reported apart (paid once per batch); the same batch in this
   process without Dask (``--workers 0``) is the reference.
3. The engine's overhead per task: --noop tasks that do nothing, sent with ``client.map``
   and collected with ``as_completed`` through a 1-worker cluster, against calling the
   same function directly; per task, in microseconds.

Usage:
  python tools/bench_batch.py [--work out/bench-batch] [--logs 200] [--flight-s 30]
                              [--workers 1,2] [--noop 500] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DISCARD = "udpout:127.0.0.1:9"


def make_logs(folder: Path, count: int, flight_s: float) -> list[Path]:
    """The cached flights, the missing ones recorded now."""
    from uav_energy.cli import main

    folder.mkdir(parents=True, exist_ok=True)
    logs = []
    for seed in range(1, count + 1):
        path = folder / f"flight{seed:04d}.mcap"
        if not path.exists():
            argv = ["sim", "--mission", "survey", "--speed", "0", "--duration", str(flight_s)]
            argv += ["--seed", str(seed), "--perturb", "0.1", "--connect", DISCARD, "--quiet"]
            with open(os.devnull, "w") as quiet:
                saved, sys.stdout = sys.stdout, quiet
                try:
                    rc = main([*argv, "--record", str(path)])
                finally:
                    sys.stdout = saved
            if rc != 0:
                raise SystemExit(f"sim failed for seed {seed}")
        logs.append(path)
    return logs


def _settings():  # type: ignore[no-untyped-def]
    from functools import partial

    from uav_energy.commands.batch_cmd import monitor_defaults
    from uav_energy.commands.monitor_args import monitor_config
    from uav_energy.fleet.tasks import BatchSettings
    from uav_energy.model.params import PHANTOM2_E300

    return BatchSettings(
        make_config=partial(monitor_config, monitor_defaults(), vehicle=PHANTOM2_E300),
        vehicle=PHANTOM2_E300,
        run_id="bench",
    )


def _warm() -> None:
    import uav_energy.fleet.tasks
    import uav_energy.pipeline  # noqa: F401


def time_batch(logs: list[Path], workers: int) -> dict[str, float]:
    """Logs per second through a local cluster of ``workers`` (its start timed apart)."""
    from uav_energy.fleet.batch import run_batch
    from uav_energy.fleet.engine import DaskEngine
    from uav_energy.fleet.inputs import collect
    from uav_energy.fleet.store import RowStore

    inputs = collect(logs)
    with tempfile.TemporaryDirectory() as tmp:
        engine = DaskEngine(workers)
        t0 = time.perf_counter()
        with engine:
            engine.client.run(_warm)
            start_s = time.perf_counter() - t0
            store = RowStore(Path(tmp) / "t.parquet")
            t1 = time.perf_counter()
            # run_batch enters the engine again: the same cluster, already warm
            outcome = run_batch(inputs, _settings(), engine, store, threading.Event())
            wall = time.perf_counter() - t1
    if outcome.failed:
        raise SystemExit(f"{outcome.failed} error rows: {outcome.failures[:1]}")
    return {"workers": workers, "logs": outcome.done, "wall_s": wall, "start_s": start_s,
            "logs_per_s": outcome.done / wall}  # fmt: skip


def time_in_process(logs: list[Path]) -> dict[str, float]:
    """The same batch in this process (``--workers 0``): the reference without Dask."""
    from uav_energy.fleet.batch import run_batch
    from uav_energy.fleet.engine import InProcessEngine
    from uav_energy.fleet.inputs import collect
    from uav_energy.fleet.store import RowStore

    inputs = collect(logs)
    _warm()
    with tempfile.TemporaryDirectory() as tmp:
        t1 = time.perf_counter()
        store = RowStore(Path(tmp) / "t.parquet")
        outcome = run_batch(inputs, _settings(), InProcessEngine(), store, threading.Event())
        wall = time.perf_counter() - t1
    return {"workers": 0, "logs": outcome.done, "wall_s": wall, "start_s": 0.0,
            "logs_per_s": outcome.done / wall}  # fmt: skip


def noop(x: int) -> int:
    return x


def time_overhead(count: int) -> dict[str, float]:
    """Per task: ``client.map`` + ``as_completed`` of a no-op, against a direct call."""
    from distributed import as_completed

    from uav_energy.fleet.engine import DaskEngine

    t0 = time.perf_counter()
    for i in range(count):
        noop(i)
    direct = (time.perf_counter() - t0) / count
    with DaskEngine(1) as engine:
        client = engine.client
        list(as_completed(client.map(noop, range(8), pure=False)))  # warm
        t1 = time.perf_counter()
        futures = client.map(noop, range(count), pure=False)
        got = sum(f.result() for f in as_completed(futures))
        engine_s = (time.perf_counter() - t1) / count
    assert got == sum(range(count))
    return {"tasks": count, "engine_us": engine_s * 1e6, "direct_us": direct * 1e6,
            "overhead_us": (engine_s - direct) * 1e6}  # fmt: skip


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--work", type=Path, default=ROOT / "out" / "bench-batch")
    p.add_argument("--logs", type=int, default=200)
    p.add_argument("--flight-s", type=float, default=30.0)
    p.add_argument("--workers", default="1,2", help="worker counts, comma separated")
    p.add_argument("--noop", type=int, default=500, help="no-op tasks for the overhead")
    p.add_argument("--json", action="store_true")
    args = p.parse_args()
    folder = args.work / f"logs-{args.flight_s:g}s"
    t0 = time.perf_counter()
    logs = make_logs(folder, args.logs, args.flight_s)
    made_s = time.perf_counter() - t0
    runs = [time_batch(logs, int(n)) for n in args.workers.split(",")]
    alone = time_in_process(logs)
    overhead = time_overhead(args.noop)
    base = runs[0]["logs_per_s"]
    out = {
        "logs": len(logs),
        "flight_s": args.flight_s,
        "cores": os.cpu_count(),
        "load_average": os.getloadavg(),
        "logs_made_s": made_s,
        "runs": runs,
        "ratio_to_first": [r["logs_per_s"] / base for r in runs],
        "in_process": alone,
        "per_task": overhead,
    }
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(
        f"{len(logs)} logs of {args.flight_s:g} s flight ({folder}; made or found in {made_s:.1f} s)"
    )
    print(f"{os.cpu_count()} cores, load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    for r, ratio in zip(runs, out["ratio_to_first"], strict=True):
        print(
            f"  {r['workers']} worker(s): {r['logs_per_s']:.2f} logs/s ({r['wall_s']:.1f} s; "
            f"cluster start {r['start_s']:.1f} s), x{ratio:.2f} of {runs[0]['workers']}"
        )
    print(
        f"  in this process, no Dask (--workers 0): {alone['logs_per_s']:.2f} logs/s "
        f"({alone['wall_s']:.1f} s)"
    )
    o = overhead
    print(
        f"engine per task: {o['engine_us']:.0f} us through the client vs {o['direct_us']:.2f} us "
        f"called directly ({o['tasks']} no-op tasks; overhead {o['overhead_us']:.0f} us)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
