"""`uav-energy validate LOG --profile profile.toml [--fit-fraction 0.3]`: how accurate the
predictions are on a flight, next to the current-only estimate a flight stack makes."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from uav_energy.commands.arguments import POLE_PAIRS, file_path, number
from uav_energy.commands.calibrate_cmd import default_plot_path, finite_json
from uav_energy.commands.common import (
    add_field_map_arg,
    add_profile_arg,
    field_map_from,
    vehicle_from,
)


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser(
        "validate",
        help="replay a log through the monitor and compare its predictions with the log",
        description="Replay a log through the energy monitor with a profile and compare the "
        "model battery current, the consumed charge and (where the log knows when the pack "
        "was empty) the remaining flight time with what the log shows, side by side with "
        "the current-only estimate a flight stack makes. --fit-fraction F calibrates on the "
        "first F of the log (by time) and validates on the rest.",
    )
    p.add_argument("log", type=file_path, metavar="LOG", help=".mcap, .ulg, .bin or .tlog")
    add_profile_arg(p)
    add_field_map_arg(p)
    p.add_argument(
        "--fit-fraction",
        type=number(0, 1, lo_open=True, hi_open=True),
        default=None,
        metavar="F",
        help="calibrate on the first F of the log (the profile is then the base) and "
        "validate on the rest, e.g. 0.3",
    )
    p.add_argument(
        "--truth",
        choices=["esc", "battery"],
        default=None,
        help="measured current: the battery's (default where the log has it: what the monitor "
        "is judged on) or the ESC sum (the motors alone)",
    )
    p.add_argument("--current-mode", default="paper", choices=["paper", "power_balance"])
    p.add_argument(
        "--rotor-source",
        choices=["auto", "commands", "current"],
        default="auto",
        help="what drives the load: auto (ESC rpm, else motor commands, else the measured "
        "current), commands (ignore ESC rpm), current (the measured current only, as a "
        "flight stack does); the result says which rung was used",
    )
    p.add_argument(
        "--plot",
        type=file_path,
        default=None,
        metavar="VALIDATE.png",
        help="figure (default: next to the profile, *_validate.png, else LOG_validate.png here)",
    )
    p.add_argument(
        "--profile-out",
        type=file_path,
        default=None,
        metavar="FILE.toml",
        help="with --fit-fraction: also write the profile calibrated on the first part",
    )
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    p.add_argument(
        "--pole-pairs", type=POLE_PAIRS, default=1, help="ESC rpm = mechanical rpm x this"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from uav_energy.calibration.plots import validation_figure
    from uav_energy.calibration.report import report_lines
    from uav_energy.calibration.validate import validate
    from uav_energy.calibration.validation_result import result_dict, result_lines
    from uav_energy.errors import InputError
    from uav_energy.outputs import check_figure_name, check_outputs, write_text
    from uav_energy.profile_file import dumps_profile

    if args.profile_out is not None and args.fit_fraction is None:
        raise InputError("--profile-out needs --fit-fraction (nothing is calibrated otherwise)")
    if args.plot is not None:
        plot = args.plot
    elif args.profile:
        plot = default_plot_path(Path(args.profile), "validate")
    else:
        plot = Path(f"{args.log.stem}_validate.png")
    check_outputs(
        {"--plot": plot, "--profile-out": args.profile_out},
        [args.log, args.profile, args.field_map],
    )
    check_figure_name("--plot", plot)
    result = validate(
        args.log,
        vehicle_from(args),
        fit_fraction=args.fit_fraction,
        truth=args.truth,
        current_mode=args.current_mode,
        pole_pairs=args.pole_pairs,
        rotor_source=args.rotor_source,
        field_map=field_map_from(args),
    )
    validation_figure(result, plot)
    if args.profile_out is not None:
        if result.calibration is not None:
            write_text(args.profile_out, dumps_profile(result.vehicle))
        else:
            print(
                f"--profile-out: {args.profile_out} not written: the fit window could not be "
                "calibrated (see the notes; --truth esc fits the ESC currents, which the log "
                "may have more of)",
                file=sys.stderr,
            )
    if args.json:
        out = result_dict(result)
        out["plot"] = str(plot)
        print(json.dumps(finite_json(out), indent=2))
    else:
        if result.calibration is not None:
            print("\n".join(report_lines(result.calibration)))
            print()
        print("\n".join(result_lines(result)))
        print(f"wrote {plot}")
    return 0
