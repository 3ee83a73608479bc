"""`uav-energy plan MISSION`: price a mission from the ground (time, energy, charge, the
verdict with the reserve, the packs it needs, the point of no return) with the monitor's
own pricer (:mod:`uav_energy.planner`)."""

from __future__ import annotations

import argparse
import json

from uav_energy.commands.arguments import PACKS, file_path, number
from uav_energy.commands.common import add_profile_arg, vehicle_from


def _wind(text: str):  # type: ignore[no-untyped-def]
    from uav_energy.errors import InputError
    from uav_energy.planner.wind import parse_wind

    try:
        return parse_wind(text)
    except InputError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


_wind.__name__ = "wind"


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser(
        "plan",
        help="price a mission before the flight: time, energy, charge, feasible with the "
        "reserve, batteries required, the point of no return",
        description="Price a mission from the ground with the model the monitor prices the "
        "rest of a mission with in flight: per leg and in total the time, energy and charge; "
        "whether the packs fly it with the reserve and with what margin; the fewest packs "
        "that do; and the point of no return (the last point from which the vehicle can "
        "still fly home with the reserve).",
    )
    p.add_argument(
        "mission",
        metavar="MISSION",
        help="a built-in mission (paper, survey) or a .toml, QGC .plan or Mission Planner "
        ".waypoints file",
    )
    add_profile_arg(p)
    p.add_argument("--packs", type=PACKS, default=None, help="packs flown (default: the profile's)")
    p.add_argument(
        "--reserve",
        type=number(0, 1, hi_open=True),
        default=None,
        metavar="F",
        help="reserve as a fraction of a pack's drawable charge (default 0.1)",
    )
    p.add_argument(
        "--wind",
        type=_wind,
        default=None,
        metavar="SPEED_M_S@FROM_DEG",
        help="a steady wind, e.g. 6@270 (6 m/s from the west); replaces the mission's wind",
    )
    p.add_argument("--current-mode", default="paper", choices=["paper", "power_balance"])
    p.add_argument("--json", action="store_true", help="print the plan as one JSON object")
    p.add_argument(
        "--plot",
        type=file_path,
        default=None,
        metavar="FILE.png",
        help="write the route coloured by state of charge and the charge against time",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from uav_energy.missions.builtin import load_mission_with_notes
    from uav_energy.outputs import check_figure_name, check_outputs
    from uav_energy.planner import plan_mission
    from uav_energy.planner.report import plan_dict, plan_lines

    if args.plot is not None:
        check_outputs({"--plot": args.plot}, [args.mission, args.profile])
        check_figure_name("--plot", args.plot)
    mission, notes = load_mission_with_notes(args.mission)
    plan = plan_mission(
        mission,
        vehicle_from(args),
        packs=args.packs,
        reserve_fraction=args.reserve,
        wind=args.wind,
        current_mode=args.current_mode,
    )
    if args.plot is not None:
        from uav_energy.planner.figure import plan_figure

        plan_figure(plan, args.plot)
    if args.json:
        out = plan_dict(plan)
        out["notes"] = list(notes)
        if args.plot is not None:
            out["plot"] = str(args.plot)
        print(json.dumps(out, indent=2, allow_nan=False))
    else:
        print("\n".join(plan_lines(plan)))
        for note in notes:
            print(f"note: {note}")
        if args.plot is not None:
            print(f"wrote {args.plot}")
    return 0
