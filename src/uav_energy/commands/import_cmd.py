"""`uav-energy import FILE -o FILE.mcap`: a .tlog, DataFlash .bin, PX4 .ulg or Betaflight
blackbox log (.bbl, .bfl, .txt; one flight of it, ``--flight``) to the project's MCAP format
(docs/importers.md); a ULog's own topics through a field map, ``--field-map FILE.toml``."""

from __future__ import annotations

import argparse
import json

from uav_energy.commands.arguments import FLIGHT, FLIGHT_HELP, file_path
from uav_energy.commands.common import Progress, add_field_map_arg, field_map_from


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser(
        "import",
        help="convert a .tlog, .bin (DataFlash), .ulg (PX4) or .bbl (Betaflight) log to MCAP",
    )
    p.add_argument("log", type=file_path)
    p.add_argument("-o", "--output", type=file_path, required=True, metavar="FILE.mcap")
    p.add_argument("--flight", type=FLIGHT, default=None, metavar="N", help=FLIGHT_HELP)
    add_field_map_arg(p)
    p.add_argument("--json", action="store_true", help="print the import report as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from uav_energy.errors import InputError
    from uav_energy.importers import import_log
    from uav_energy.outputs import check_outputs

    if not args.log.exists():
        raise InputError(f"{args.log}: no such file", hint="give a .tlog, .bin, .ulg or .bbl log")
    check_outputs({"-o": args.output}, [args.log, args.field_map])
    field_map = field_map_from(args)
    progress = Progress(enabled=not args.json)
    try:
        report = import_log(
            args.log,
            args.output,
            progress=lambda f: progress.update(f"import {100 * f:5.1f}%", 100 * f, plain_every=50),
            flight=args.flight,
            field_map=field_map,
        )
    finally:
        progress.done()
    if args.json:
        print(json.dumps(report.to_json(), indent=2))
        return 0
    total = sum(report.written.values())
    span = ((report.end_unix_ns or 0) - (report.start_unix_ns or 0)) / 1e9
    print(
        f"imported {report.source} ({report.format}) -> {report.output}: {total} messages over {span:.1f} s "
        f"(time base: {report.time_base})"
    )
    for kind, n in sorted(report.written.items()):
        print(f"  {kind:<24} {n}")
    for w in report.warnings:
        print(f"  warning: {w}")
    for p in report.problems:
        print(f"  problem: {p}")
    for note in report.notes:
        print(f"  note: {note}")
    return 0
