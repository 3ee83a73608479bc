"""`uav-energy batch PATH...`: every log through the monitor on Dask, one Parquet row each
(docs/fleet.md)."""

from __future__ import annotations

import argparse
import json
import sys
from functools import partial
from pathlib import Path

from uav_energy.commands.arguments import file_path, integer, nonempty
from uav_energy.commands.common import Progress, add_profile_arg, install_stop_handlers
from uav_energy.errors import InputError, one_line

WORKERS = integer(0, 1024)


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser(
        "batch",
        help="replay many logs through the monitor on Dask: one Parquet row per log",
        description="Each log (files, folders searched recursively, globs; .mcap .ulg .bin "
        ".tlog .bbl) is one task: import, replay through the monitor headless, optionally "
        "calibrate, then one row of the table (docs/fleet.md). A log that cannot be read "
        "becomes an error row; the batch goes on. Needs the extra uav-energy[fleet].",
    )
    p.add_argument(
        "paths", nargs="+", metavar="PATH", help="log files, folders or globs; local or fsspec URLs"
    )
    p.add_argument(
        "--out",
        type=file_path,
        default=Path("flights.parquet"),
        metavar="FILE.parquet",
        help="the table to write (default %(default)s)",
    )
    engine = p.add_mutually_exclusive_group()
    engine.add_argument(
        "--workers",
        type=WORKERS,
        default=None,
        metavar="N",
        help="a local cluster of N worker processes (default: one per core); 0: no Dask, "
        "every log in this process, one after the other",
    )
    engine.add_argument(
        "--scheduler",
        type=nonempty,
        default=None,
        metavar="tcp://HOST:PORT",
        help="the address of a running Dask scheduler, whose workers do the logs",
    )
    vehicle = p.add_mutually_exclusive_group()
    add_profile_arg(vehicle)  # type: ignore[arg-type]
    vehicle.add_argument(
        "--calibrate",
        action="store_true",
        help="the pack columns from calibrate's fit of each log alone (default: the fleet's "
        "pack health: internal resistance and capacity with their standard errors, where "
        "the log identifies them)",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue the table at --out: logs with an ok row there (same sha256) are not "
        "read again; logs with an error row are",
    )
    p.add_argument("--json", action="store_true", help="print the outcome as one JSON object")
    p.set_defaults(func=run)


def monitor_defaults() -> argparse.Namespace:
    """The replay command's monitor options at their defaults (batch exposes --profile)."""
    from uav_energy.commands.monitor_args import add_monitor_args

    p = argparse.ArgumentParser(add_help=False)
    add_monitor_args(p)
    return p.parse_args([])


def _logs(n: int) -> str:
    return f"{n} log{'s' if n != 1 else ''}"


def _duration(seconds: float | None) -> str:
    if seconds is None:
        return "--"
    s = round(seconds)
    return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s"


def run(args: argparse.Namespace) -> int:
    from uav_energy.fleet import extras

    extras.require("batch", extras.PARQUET + (() if args.workers == 0 else extras.ENGINE))
    import uuid

    from uav_energy.commands.common import vehicle_from
    from uav_energy.commands.monitor_args import monitor_config
    from uav_energy.fleet.batch import Tally, run_batch
    from uav_energy.fleet.engine import DaskEngine, InProcessEngine, check_scheduler
    from uav_energy.fleet.inputs import candidates, collect
    from uav_energy.fleet.store import RowStore
    from uav_energy.fleet.tasks import BatchSettings
    from uav_energy.outputs import check_outputs

    found, skipped = candidates(args.paths)
    check_outputs({"--out": args.out}, [*found, args.profile])
    if args.out.exists() and not args.resume:
        raise InputError(
            f"--out {args.out}: the table exists",
            hint="--resume continues it; or remove it, or give another --out",
        )
    if args.scheduler is not None:
        check_scheduler(args.scheduler)  # before the logs are read
    vehicle = vehicle_from(args)
    progress = Progress(enabled=not args.json)
    stop = install_stop_handlers()

    def hashing(i: int, n: int) -> None:
        progress.update(f"batch: reading {i + 1}/{n} logs (sha256)", i, plain_every=500)

    inputs = collect(found, skipped, progress=hashing)
    if not inputs.logs:
        what = inputs.skipped_line() or "the paths hold no files"
        raise InputError(
            f"{' '.join(args.paths)}: no log to read ({what})",
            hint="give .mcap, .ulg, .bin, .tlog or .bbl logs, or folders holding them",
        )
    store = RowStore(args.out)
    resume_done: set[str] = set()
    if args.resume and args.out.exists():
        resumed = store.resume(vehicle.name, args.calibrate)
        resume_done = resumed.done
    settings = BatchSettings(
        make_config=partial(monitor_config, monitor_defaults(), vehicle=vehicle),
        vehicle=vehicle,
        calibrate=args.calibrate,
        run_id=uuid.uuid4().hex[:12],
    )
    engine = InProcessEngine() if args.workers == 0 else DaskEngine(args.workers, args.scheduler)

    def show(t: Tally) -> None:
        bar = "#" * (40 * t.done // max(t.total, 1))
        progress.update(
            f"batch [{bar:<40}] {t.done}/{t.total} done, {t.failed} failed, "
            f"ETA {_duration(t.eta_s)}",
            t.done,
            plain_every=max(t.total // 20, 1),
            final=t.done >= t.total,
        )

    try:
        outcome = run_batch(
            inputs, settings, engine, store, stop, resume_done=resume_done, on_row=show
        )
    finally:
        progress.done()
    if args.json:
        print(json.dumps(outcome.as_dict(), indent=2))
    else:
        _print_outcome(outcome, inputs.skipped_line())
    if outcome.failed and not args.json:
        first = outcome.failures[0]
        print(
            one_line(
                f"uav-energy: warning: {outcome.failed} of {_logs(outcome.done)} are error rows "
                f"(first: {first['error']})"
            ),
            file=sys.stderr,
        )
    if outcome.interrupted:
        print(
            one_line(
                f"uav-energy: interrupted: {_logs(outcome.done)} written to {outcome.out}, "
                f"{outcome.not_done} not done (batch --resume does them)"
            ),
            file=sys.stderr,
        )
        return 130
    return 0


def _print_outcome(o, skipped_line: str) -> None:  # type: ignore[no-untyped-def]
    rows = [
        ("table", o.out),
        (
            "engine",
            f"{o.engine} ({o.workers} worker{'s' if o.workers != 1 else ''})"
            if o.workers
            else o.engine,
        ),
        ("logs", f"{o.logs}" + (f" ({skipped_line})" if skipped_line else "")),
        ("already in the table", f"{o.resumed}"),
        ("done now", f"{o.done} ({o.failed} error rows) in {o.wall_s:.1f} s"),
    ]
    if o.not_done:
        rows.append(("not done", f"{o.not_done} (interrupted: --resume does them)"))
    for f in o.failures[:10]:
        rows.append(("error", f["error"]))
    if len(o.failures) > 10:
        rows.append(("error", f"... {len(o.failures) - 10} more (the table's error column)"))
    width = max(len(k) for k, _ in rows)
    for k, v in rows:
        print(one_line(f"{k:<{width}}  {v}"))
