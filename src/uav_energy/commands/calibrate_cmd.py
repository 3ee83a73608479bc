"""`uav-energy calibrate LOG [LOG...] -o profile.toml`: fit a vehicle profile to logs."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from uav_energy.commands.arguments import POLE_PAIRS, SECONDS_POSITIVE, file_path
from uav_energy.commands.common import (
    add_field_map_arg,
    add_profile_arg,
    field_map_from,
    vehicle_from,
)
from uav_energy.errors import one_line


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser(
        "calibrate",
        help="fit the motor and pack model to a real airframe's logs; write a profile",
        description="Fit the motor model (eqs. current and DCmotor) to the logged rotor speeds "
        "and the battery (default) or ESC currents, and what the log says about the pack; "
        "check that the current can be what the rotor speeds draw; print a fit report, write "
        "the profile (TOML) and a figure. What the data cannot identify keeps the base "
        "profile's value and is reported as such.",
    )
    p.add_argument(
        "logs", nargs="+", type=file_path, metavar="LOG", help=".mcap, .ulg, .bin or .tlog"
    )
    p.add_argument(
        "-o",
        "--output",
        type=file_path,
        required=True,
        metavar="PROFILE.toml",
        help="profile to write",
    )
    add_profile_arg(p)
    add_field_map_arg(p)
    p.add_argument(
        "--truth",
        choices=["esc", "battery"],
        default=None,
        help="current to fit: the battery's (default where every log has one: the monitor is "
        "judged on it; the gap to the ESC sum becomes [avionics] current_a) or the ESC currents "
        "(the motors alone)",
    )
    p.add_argument(
        "--plot",
        type=file_path,
        default=None,
        metavar="FIT.png",
        help="figure of measured vs fitted power (default: next to the profile, *_fit.png)",
    )
    p.add_argument("--json", action="store_true", help="print the report as one JSON object")
    p.add_argument(
        "--pole-pairs", type=POLE_PAIRS, default=1, help="ESC rpm = mechanical rpm x this"
    )
    p.add_argument(
        "--accel-window",
        type=SECONDS_POSITIVE,
        default=None,
        metavar="S",
        help="half-width of the dv/dt smoothing window (default 1.5 x the ESC sample spacing)",
    )
    p.set_defaults(func=run)


WARNED = "warned"
"""The profile's comment lines that hold calibrate's warnings."""


def default_plot_path(profile: Path, suffix: str) -> Path:
    return profile.with_name(f"{profile.stem}_{suffix}.png")


def finite_json(value: object) -> object:
    """NaN and infinities as null, so the output is strict JSON."""
    import math

    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [finite_json(v) for v in value]
    return value


def run(args: argparse.Namespace) -> int:
    from uav_energy.calibration.calibrate import calibrate_logs
    from uav_energy.calibration.plots import calibration_figure
    from uav_energy.calibration.report import report_dict, report_lines
    from uav_energy.outputs import (
        check_distinct_inputs,
        check_figure_name,
        check_outputs,
        write_text,
    )
    from uav_energy.profile_file import dumps_profile, loads_profile

    plot = args.plot or default_plot_path(args.output, "fit")
    check_outputs({"-o": args.output, "--plot": plot}, [*args.logs, args.profile, args.field_map])
    check_figure_name("--plot", plot)
    check_distinct_inputs("LOG", args.logs)
    base = vehicle_from(args)
    result = calibrate_logs(
        args.logs,
        base,
        truth=args.truth,
        half_window_s=args.accel_window,
        pole_pairs=args.pole_pairs,
        field_map=field_map_from(args),
    )
    text = dumps_profile(result.vehicle)
    if result.warnings:
        # the profile carries what calibrate judged of it: a later --profile shows it
        text = "".join(f"# calibrate {WARNED}: {one_line(w)}\n" for w in result.warnings) + text
    loads_profile(text, source=str(args.output))  # what sim, replay and live will read
    calibration_figure(result, plot)  # first: if it cannot be written, the profile is kept
    write_text(args.output, text)
    if args.json:
        out = report_dict(result)
        out["profile"] = str(args.output)
        out["plot"] = str(plot)
        print(json.dumps(finite_json(out), indent=2))
        print(f"wrote {args.output}, {plot}", file=sys.stderr)
    else:
        print("\n".join(report_lines(result)))
        print(f"wrote {args.output} (use it with --profile in sim, replay, live) and {plot}")
    if result.warnings:
        print(
            f"uav-energy: warning: {args.output}: calibrate judged the fit not physical "
            f"({len(result.warnings)} warning{'s' if len(result.warnings) > 1 else ''}, kept "
            "as comments in the profile): check the log's current sensor and the base profile",
            file=sys.stderr,
        )
    return 0
