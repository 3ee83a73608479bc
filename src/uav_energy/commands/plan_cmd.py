"""`uav-energy plan MISSION`: price a mission from the ground (time, energy, charge, the
verdict with the reserve, the packs it needs, the point of no return) with the monitor's
own pricer (:mod:`uav_energy.planner`)."""

from __future__ import annotations

import argparse
import json
import time
from typing import TYPE_CHECKING

from uav_energy.commands.arguments import PACKS, file_path, number
from uav_energy.commands.common import Progress, add_profile_arg, vehicle_from
from uav_energy.errors import InputError

if TYPE_CHECKING:
    from uav_energy.missions.mission import Mission
    from uav_energy.model.params import VehicleParams
    from uav_energy.planner.wind_sweep import WindSweep


def _wind(text: str):  # type: ignore[no-untyped-def]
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
        nargs="?",
        default=None,
        help="a built-in mission (paper, survey), a .toml, QGC .plan or Mission Planner "
        ".waypoints file, or a flight log holding its mission (.ulg, .bin, .tlog, .mcap)",
    )
    p.add_argument(
        "--connect",
        default=None,
        metavar="URL",
        help="download the mission from a live vehicle instead (e.g. udpin:127.0.0.1:14550, "
        "listening like a ground station)",
    )
    p.add_argument(
        "--connect-timeout",
        type=number(0, 600, lo_open=True, unit="s"),
        default=10.0,
        metavar="S",
        help="give up on --connect after S seconds without a whole mission (default 10)",
    )
    p.add_argument(
        "--allow-remote", action="store_true", help="--connect: allow a non-loopback address"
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
    sweep = p.add_argument_group(
        "wind sweep", "the margin over wind speed and direction (docs/planning.md, 'Wind sweep')"
    )
    sweep.add_argument(
        "--wind-sweep",
        action="store_true",
        help="price the mission in a steady wind of every swept speed from every swept "
        "direction: a table of the margins (in --json: wind_sweep)",
    )
    sweep.add_argument(
        "--sweep-max-speed",
        type=number(0, 100, unit="m/s"),
        default=12.0,
        metavar="M_S",
        help="the highest wind speed swept (default 12 m/s)",
    )
    sweep.add_argument(
        "--sweep-speed-step",
        type=number(0, 100, lo_open=True, unit="m/s"),
        default=2.0,
        metavar="M_S",
        help="wind speeds 0, step, .. max (default 2 m/s)",
    )
    sweep.add_argument(
        "--sweep-direction-step",
        type=number(0, 180, lo_open=True, unit="deg"),
        default=30.0,
        metavar="DEG",
        help="directions 0, step, .. below 360 deg, the bearing the wind blows from (default 30)",
    )
    sweep.add_argument(
        "--sweep-plot",
        type=file_path,
        default=None,
        metavar="FILE.png",
        help="write the sweep as a polar PNG with the feasibility boundary (implies --wind-sweep)",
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
    from uav_energy.outputs import check_figure_name, check_outputs
    from uav_energy.planner import plan_mission
    from uav_energy.planner.report import plan_dict, plan_lines, sweep_dict, sweep_lines
    from uav_energy.planner.wind_sweep import sweep_axes

    if (args.mission is None) == (args.connect is None):
        raise InputError(
            "plan needs one mission: MISSION (a name, a file or a log) or --connect URL",
            hint="e.g. `uav-energy plan survey` or `uav-energy plan --connect udpin:127.0.0.1:14550`",
        )
    sweeping = args.wind_sweep or args.sweep_plot is not None
    check_outputs(
        {"--plot": args.plot, "--sweep-plot": args.sweep_plot}, [args.mission, args.profile]
    )
    for flag in ("plot", "sweep_plot"):
        if getattr(args, flag) is not None:
            check_figure_name("--" + flag.replace("_", "-"), getattr(args, flag))
    if sweeping and args.wind is not None:
        raise InputError(
            "--wind-sweep sweeps the wind: it cannot be given with --wind",
            hint="leave out --wind (or --wind-sweep)",
        )
    axes = (
        sweep_axes(args.sweep_max_speed, args.sweep_speed_step, args.sweep_direction_step)
        if sweeping
        else None
    )
    mission, notes = _mission(args)
    vehicle = vehicle_from(args)
    sweep = None
    if axes is not None:
        sweep = _sweep(mission, vehicle, axes, args)
        if args.sweep_plot is not None:
            from uav_energy.planner.figure import sweep_figure

            sweep_figure(sweep, args.sweep_plot, mission.name)
    plan = plan_mission(
        mission,
        vehicle,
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
        if sweep is not None:
            out["wind_sweep"] = sweep_dict(sweep)
        if args.plot is not None:
            out["plot"] = str(args.plot)
        if args.sweep_plot is not None:
            out["sweep_plot"] = str(args.sweep_plot)
        print(json.dumps(out, indent=2, allow_nan=False))
    else:
        print("\n".join(plan_lines(plan)))
        if sweep is not None:
            print()
            print("\n".join(sweep_lines(sweep)))
        for note in notes:
            print(f"note: {note}")
        for written in (args.plot, args.sweep_plot):
            if written is not None:
                print(f"wrote {written}")
    return 0


def _mission(args: argparse.Namespace) -> tuple[Mission, tuple[str, ...]]:
    """MISSION (a built-in, a mission file or a log), or the mission of the vehicle at
    --connect."""
    if args.connect is None:
        from uav_energy.planner.mission_source import load_plan_mission

        return load_plan_mission(args.mission)
    from uav_energy.mavlink.connection import check_address
    from uav_energy.planner.mission_download import mission_from_vehicle

    check_address(args.connect, args.allow_remote)
    return mission_from_vehicle(
        args.connect, timeout_s=args.connect_timeout, allow_remote=args.allow_remote
    )


def _sweep(
    mission: Mission,
    vehicle: VehicleParams,
    axes: tuple[tuple[float, ...], tuple[float, ...]],
    args: argparse.Namespace,
) -> WindSweep:
    """The wind sweep, with a progress bar on stderr once it has taken a second."""
    from uav_energy.planner.wind_sweep import sweep_wind

    progress = Progress()
    t0 = time.monotonic()
    shown = False

    def show(done: int, total: int) -> None:
        nonlocal shown
        if not shown and time.monotonic() - t0 < 1.0 and done < total:
            return
        if not shown and done == total:
            return  # finished within a second: no bar
        shown = True
        frac = done / total
        bar = "#" * int(frac * 40)
        progress.update(
            f"wind sweep [{bar:<40}] {done}/{total}",
            100 * frac,
            plain_every=25,
            final=done == total,
        )

    speeds, dirs = axes
    sweep = sweep_wind(
        mission,
        vehicle,
        speeds,
        dirs,
        packs=args.packs,
        reserve_fraction=args.reserve,
        current_mode=args.current_mode,
        progress=show,
    )
    if shown:
        progress.done()
    return sweep
