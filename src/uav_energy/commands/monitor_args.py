"""Arguments shared by `replay` and `live`: how to configure the monitor."""

from __future__ import annotations

import argparse

from uav_energy.commands.arguments import PACKS, POLE_PAIRS, SYSTEM_ID, file_path, number
from uav_energy.commands.common import add_profile_arg, vehicle_from
from uav_energy.estimator.config import MonitorConfig
from uav_energy.model.params import VehicleParams


def add_monitor_args(p: argparse.ArgumentParser) -> None:
    add_profile_arg(p)
    p.add_argument(
        "--mission",
        default=None,
        help="mission file (.plan/.waypoints/.toml) or built-in name giving waypoints and comm loads",
    )
    p.add_argument("--current-mode", default="paper", choices=["paper", "power_balance"])
    p.add_argument(
        "--reserve",
        type=number(0, 1, hi_open=True),
        default=None,
        metavar="FRACTION",
        help="reserve as a fraction of the available well (default: the vehicle's own "
        "low-battery threshold from the log, BAT_LOW_THR or BATT_LOW_MAH, else 0.10)",
    )
    p.add_argument(
        "--packs",
        type=PACKS,
        default=None,
        metavar="N",
        help="packs the vehicle flies on (default: the profile's pack_count)",
    )
    p.add_argument(
        "--pole-pairs", type=POLE_PAIRS, default=1, help="ESC rpm = mechanical rpm x this"
    )
    p.add_argument(
        "--safety-factor",
        type=number(1, 100),
        default=1.2,
        help="the return's time is multiplied by this (default %(default)s)",
    )
    p.add_argument(
        "--safety-margin",
        type=number(0, unit="s"),
        default=60.0,
        metavar="S",
        help="seconds kept on top of the return (default %(default)s)",
    )
    p.add_argument(
        "--sysid", type=SYSTEM_ID, default=None, help="system id to follow (default: first vehicle)"
    )
    p.add_argument(
        "--export",
        type=file_path,
        default=None,
        metavar="FILE.mcap",
        help="export predictions to MCAP",
    )
    p.add_argument(
        "--copy-input", action="store_true", help="also copy the input stream into the export"
    )
    p.add_argument(
        "--adapt",
        choices=["auto", "on", "off"],
        default="auto",
        help="learn the vehicle from its measured current and pack reports (auto: once "
        "the vehicle measures something; off: trust the profile)",
    )
    p.add_argument(
        "--rotor-source",
        choices=["auto", "commands", "thrust", "current"],
        default="auto",
        help="what drives the load: auto (ESC rpm, else motor commands, else the thrust the "
        "accelerometer measures, else the measured current), commands (ignore ESC rpm), "
        "thrust (ignore rpm and commands), current (the measured current only, as a "
        "flight stack does)",
    )
    p.add_argument(
        "--profile-out",
        type=file_path,
        default=None,
        metavar="FILE.toml",
        help="write the learnt vehicle as a profile (--profile loads it)",
    )
    p.add_argument(
        "--external-force",
        default=None,
        metavar="FX,FY,FZ",
        help="F_e in N, ENU, gravity included (default: gravity + WIND/WIND_COV telemetry)",
    )
    p.add_argument(
        "--dlc-source", default=None, metavar="X,Y,Z", help="DLC source position, ENU m from home"
    )
    p.add_argument(
        "--dlc-power",
        type=number(0, lo_open=True, unit="W"),
        default=None,
        metavar="W",
        help="DLC source power (default: the eq. DLC2 bound)",
    )


def _vec(
    flag: str, text: str | None, limits: tuple[float, float, float], unit: str
) -> tuple[float, float, float] | None:
    """Three finite numbers, each within +/- its limit (the missions' bounds: 1e300 would
    overflow the model's arithmetic)."""
    import math

    from uav_energy.errors import InputError

    if text is None:
        return None
    parts = text.split(",")
    try:
        values = tuple(float(x) for x in parts)
    except ValueError:
        values = ()
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise InputError(f"{flag} {text!r}: give three finite numbers, e.g. {flag} -5,3,-12.74")
    if any(abs(v) > lim for v, lim in zip(values, limits, strict=True)):
        within = ", ".join(f"+/-{lim:g}" for lim in limits)
        raise InputError(f"{flag} {text!r}: each must be within {within} {unit}")
    return values  # type: ignore[return-value]


def monitor_config(
    args: argparse.Namespace,
    log_mission_name: str | None = None,
    *,
    vehicle: VehicleParams | None = None,
) -> MonitorConfig:
    """The monitor's configuration from the command's arguments; ``vehicle``: the
    ``--profile`` already loaded (``batch`` loads it once, not once per log)."""
    from uav_energy.missions import builtin_names, load_mission
    from uav_energy.missions.waypoint import MAX_ALTITUDE_M, MAX_FORCE_N, MAX_HORIZONTAL_M

    mission = None
    if args.mission:
        mission = load_mission(args.mission)
    elif log_mission_name and log_mission_name in builtin_names():
        mission = load_mission(log_mission_name)  # a simulator log names its built-in mission
    return MonitorConfig(
        external_force_n=_vec("--external-force", args.external_force, (MAX_FORCE_N,) * 3, "N"),
        dlc_source_m=_vec(
            "--dlc-source", args.dlc_source, (MAX_HORIZONTAL_M,) * 2 + (MAX_ALTITUDE_M,), "m"
        ),
        dlc_source_power_w=args.dlc_power,
        vehicle=vehicle if vehicle is not None else vehicle_from(args),
        current_mode=args.current_mode,
        reserve_fraction=args.reserve,
        safety_factor=args.safety_factor,
        safety_margin_s=args.safety_margin,
        system_id=args.sysid,
        pole_pairs=args.pole_pairs,
        pack_count=getattr(args, "packs", None),
        mission=mission,
        adapt={"auto": None, "on": True, "off": False}[getattr(args, "adapt", "auto")],
        rotor_source=getattr(args, "rotor_source", "auto"),
    )
