"""The `uav-energy` command line. Subcommands stay thin: they parse, call the library,
and turn the project's errors into one line and an exit code."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from uav_energy.errors import UavEnergyError, one_line


def _vehicle(args: argparse.Namespace):
    from uav_energy.model.params import PHANTOM2_E300
    from uav_energy.profile_file import load_profile

    return load_profile(args.profile) if getattr(args, "profile", None) else PHANTOM2_E300


def cmd_paper(args: argparse.Namespace) -> int:
    from uav_energy.model.motor import check_variant
    from uav_energy.paper.report import paper_json, paper_text

    if args.figures:
        from uav_energy.outputs import check_outputs
        from uav_energy.paper.figures import FIGURE_NAMES

        folder = Path(args.figures)
        check_outputs({}, folders={"--figures": folder})
        if folder.is_dir():  # a folder to be made cannot hold an input
            # together: two names that are one file (a link) are refused too
            check_outputs(
                {f"--figures ({name})": folder / name for name in FIGURE_NAMES}, [args.profile]
            )
    vehicle = _vehicle(args)
    variant = check_variant(args.variant)
    if args.json:
        print(json.dumps(paper_json(vehicle, variant), indent=2))
    else:
        print(paper_text(vehicle, variant))
    if args.figures:
        from uav_energy.paper.figures import write_figures

        for path in write_figures(args.figures, vehicle, variant=variant):
            print(f"wrote {path}", file=sys.stderr)
    return 0


def build_parser() -> argparse.ArgumentParser:
    from uav_energy.commands.arguments import OneLineParser, nonempty

    parser = OneLineParser(
        prog="uav-energy",
        description="Energy monitor and co-simulator for quadrotor UAVs "
        "(Jaafar & Yanikomeroglu energy model + KiBaM).",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("paper", help="reproduce the paper's Section V experiment")
    p.add_argument("--variant", default="corrected", help="corrected (default) or as_printed")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--figures", type=nonempty, metavar="DIR", help="write Figs. 1-5 as PNG into DIR"
    )
    p.add_argument("--profile", metavar="FILE.toml", help="vehicle profile overriding Table I")
    p.set_defaults(func=cmd_paper)

    from uav_energy.commands import import_cmd, live_cmd, replay_cmd, sim_cmd

    sim_cmd.add_parser(sub)
    replay_cmd.add_parser(sub)
    live_cmd.add_parser(sub)
    import_cmd.add_parser(sub)
    from uav_energy.commands import demo_cmd

    demo_cmd.add_parser(sub)
    from uav_energy.commands import calibrate_cmd, validate_cmd

    calibrate_cmd.add_parser(sub)
    validate_cmd.add_parser(sub)
    from uav_energy.commands import batch_cmd, plan_cmd

    plan_cmd.add_parser(sub)
    batch_cmd.add_parser(sub)
    from uav_energy.commands import fleet_cmd

    fleet_cmd.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    try:
        parser = build_parser()  # imports the commands: Ctrl-C may come in the meantime
    except KeyboardInterrupt:
        print("uav-energy: interrupted", file=sys.stderr)
        return 130
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except UavEnergyError as err:
        hint = f" (hint: {err.hint})" if err.hint else ""
        print(one_line(f"uav-energy: error: {err}{hint}"), file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt:
        print("uav-energy: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except OSError as err:  # the disk full, a device gone: what and where, in one line
        where = f"{err.filename}: " if err.filename else ""
        print(one_line(f"uav-energy: error: {where}{err.strerror or err}"), file=sys.stderr)
        return 1
