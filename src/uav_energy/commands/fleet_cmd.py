"""`uav-energy fleet flights.parquet`: each vehicle's flights in time order, its packs'
internal resistance and capacity trends, its energy per minute of hover and the flights
that stand out (:mod:`uav_energy.fleet.report`)."""

from __future__ import annotations

import argparse
import json
import sys

from uav_energy.commands.arguments import file_path, nonempty
from uav_energy.errors import one_line


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser(
        "fleet",
        help="report a flights table (uav-energy batch): pack ageing per vehicle, energy per "
        "minute of hover, outlier flights",
        description="Read the flights table uav-energy batch wrote (one row per log) and "
        "report each vehicle's flights in time order: the internal resistance and capacity "
        "of its pack with their trends per flight and per day (weighted linear fits with "
        "their uncertainty), the energy per minute of hover, and the flights whose hover "
        "power or energy per minute stands out from the vehicle's history (median/MAD). "
        "Rows with status error are counted and listed, not used.",
    )
    p.add_argument("table", type=file_path, metavar="FLIGHTS.parquet", help="the flights table")
    p.add_argument(
        "--plot",
        type=nonempty,
        default=None,
        metavar="DIR",
        help="write one PNG per vehicle into DIR (made if missing)",
    )
    p.add_argument("--json", action="store_true", help="print the report as one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from uav_energy.fleet.render import report_dict, report_lines
    from uav_energy.fleet.report import fleet_report
    from uav_energy.outputs import check_outputs

    if args.plot is not None:
        check_outputs({}, folders={"--plot": args.plot})  # before any work
    report = fleet_report(args.table)
    written = []
    if args.plot is not None:
        from uav_energy.fleet.plots import write_plots

        written = write_plots(report, args.plot, [str(args.table)])
    if args.json:
        out = report_dict(report)
        out["plots"] = [str(p) for p in written]
        print(json.dumps(out, indent=2, allow_nan=False))
    else:
        # names and messages come from logs: kept on their line (control characters escaped)
        print("\n".join(one_line(line) for line in report_lines(report)))
        for path in written:
            print(f"wrote {path}")
    if not report.vehicles:
        why = f"all {report.rows} rows are errors" if report.rows else "the table has no rows"
        print(one_line(f"uav-energy: error: no flight to report: {why}"), file=sys.stderr)
        return 1
    return 0
