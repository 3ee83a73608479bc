#!/usr/bin/env python3
"""Generate an ageing fleet of simulated flights (uav_energy.sim.ageing_fleet): several
vehicles, each flying flights in time order while its pack's internal resistance rises and
its capacity falls, one flight with a damaged motor; the truth beside as fleet_truth.json.

Usage: python tools/make_fleet.py OUT_DIR [--vehicles 3] [--flights 10] [--duration 90]
                                  [--seed 0] [--outlier V,F | --no-outlier]
(default outlier: vehicle 1, flight 6 of 10)
Then: uav-energy batch OUT_DIR --out flights.parquet && uav-energy fleet flights.parquet
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from uav_energy.sim.ageing_fleet import AgeingSpec, make_fleet


def _pair(text: str) -> tuple[int, int]:
    try:
        v, f = (int(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: give VEHICLE,FLIGHT (from 0)") from None
    return v, f


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="folder for the logs and fleet_truth.json")
    ap.add_argument("--vehicles", type=int, default=3)
    ap.add_argument("--flights", type=int, default=10)
    ap.add_argument("--duration", type=float, default=90.0, help="seconds per flight")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--outlier",
        type=_pair,
        default=None,
        metavar="V,F",
        help="the flight with the damaged motor (default: vehicle 1 (or 0), flight 2/3 of the "
        "way; none with fewer than 5 flights)",
    )
    ap.add_argument("--no-outlier", action="store_true")
    args = ap.parse_args()
    if args.vehicles < 1 or args.flights < 1 or not args.duration > 0:
        ap.error("--vehicles and --flights must be >= 1, --duration > 0")
    outlier = args.outlier
    if outlier is None and args.flights >= 5:
        outlier = (min(1, args.vehicles - 1), (2 * args.flights) // 3)
    if args.no_outlier:
        outlier = None
    if outlier is not None and not (
        0 <= outlier[0] < args.vehicles and 0 <= outlier[1] < args.flights
    ):
        ap.error(f"--outlier {outlier}: no such vehicle/flight")
    spec = AgeingSpec(args.vehicles, args.flights, args.duration, args.seed, outlier)
    wall = time.monotonic()
    truth = make_fleet(spec, args.out)
    doc = json.loads(truth.read_text())
    print(
        f"{len(doc['flights'])} flights of {args.vehicles} vehicles in {args.out} "
        f"({time.monotonic() - wall:.1f} s); truth: {truth}",
        file=sys.stderr,
    )
    for v in doc["vehicles"]:
        print(
            f"  sys{v['system_id']}: R_int {1e3 * v['r0_ohm']:.2f} mOhm "
            f"{1e3 * v['r_slope_ohm_per_flight']:+.3f} mOhm/flight, capacity "
            f"{v['c0_as']:.0f} As {v['c_slope_as_per_flight']:+.1f} As/flight",
            file=sys.stderr,
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
