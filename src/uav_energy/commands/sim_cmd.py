"""`uav-energy sim`: the synthetic MAVLink vehicle."""

from __future__ import annotations

import argparse
import json
import sys
from contextlib import nullcontext
from dataclasses import asdict

from uav_energy.commands.arguments import (
    PACKS,
    POLE_PAIRS,
    PROBABILITY,
    SECONDS,
    SECONDS_POSITIVE,
    SEED,
    SPEED_FACTOR,
    SYSTEM_ID,
    file_path,
    number,
)
from uav_energy.commands.common import (
    Progress,
    add_profile_arg,
    install_stop_handlers,
    vehicle_from,
)
from uav_energy.errors import InputError
from uav_energy.outputs import PendingFile, check_outputs
from uav_energy.sim.perturb import MAX_FRACTION


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sim",
        help="run the synthetic MAVLink vehicle",
        description="A synthetic quadrotor flying a mission with the paper's model, "
        "speaking MAVLink 2 (ardupilotmega) over UDP/TCP like an autopilot.",
    )
    p.add_argument(
        "--connect",
        default="udpout:127.0.0.1:14550",
        help="pymavlink connection string (udpout:, udpin:, tcp:, tcpin:); default %(default)s",
    )
    p.add_argument(
        "--mission",
        default="paper",
        help="a .plan, .waypoints or .toml file, or a built-in: paper, survey",
    )
    add_profile_arg(p)
    p.add_argument(
        "--speed", type=SPEED_FACTOR, default=1.0, help="x real time; 0 = as fast as possible"
    )
    p.add_argument(
        "--duration",
        type=SECONDS_POSITIVE,
        default=None,
        metavar="S",
        help="stop after S sim seconds (default: 5 s after the vehicle, its packs empty, has "
        "come down and disarmed)",
    )
    p.add_argument(
        "--record",
        type=file_path,
        default=None,
        metavar="FILE.mcap",
        help="record the emitted stream",
    )
    p.add_argument(
        "--seed",
        type=SEED,
        default=0,
        help="seeds every draw: gusts, faults, rpm noise, --perturb (default %(default)s)",
    )
    p.add_argument(
        "--perturb",
        type=number(0, MAX_FRACTION),
        default=0.0,
        metavar="F",
        help="fly a vehicle whose mass, drag, motor losses and pack are each drawn within "
        "+-F of the profile's (0 = the profile itself); the drawn profile is recorded in "
        "/truth/summary",
    )
    p.add_argument(
        "--packs",
        type=PACKS,
        default=None,
        help="number of packs (default: the profile's)",
    )
    p.add_argument("--current-mode", default="paper", choices=["paper", "power_balance"])
    p.add_argument(
        "--motor-lag",
        type=number(0, 10, unit="s"),
        default=0.0,
        metavar="S",
        help="first-order motor time constant",
    )
    p.add_argument(
        "--rpm-noise",
        type=number(0, unit="rad/s"),
        default=0.0,
        metavar="RAD_S",
        help="rpm measurement noise (1 sigma)",
    )
    p.add_argument(
        "--pole-pairs", type=POLE_PAIRS, default=1, help="ESC rpm = mechanical rpm x this (eRPM)"
    )
    p.add_argument("--physics-dt", type=number(1e-4, 1, unit="s"), default=0.02, metavar="S")
    p.add_argument(
        "--rate",
        action="append",
        default=[],
        metavar="MSG=HZ",
        help="telemetry rate, e.g. ESC_TELEMETRY_1_TO_4=50 (repeatable)",
    )
    p.add_argument("--loss", type=PROBABILITY, default=0.0, help="drop probability per frame")
    p.add_argument(
        "--duplicate", type=PROBABILITY, default=0.0, help="duplicate probability per frame"
    )
    p.add_argument("--reorder", type=PROBABILITY, default=0.0, help="reorder probability per frame")
    p.add_argument("--dropout", type=SECONDS, default=0.0, metavar="S", help="link dropout length")
    p.add_argument(
        "--dropout-at", type=SECONDS, default=30.0, metavar="S", help="dropout start (sim time)"
    )
    p.add_argument(
        "--gusts", type=number(0, unit="N"), default=0.0, metavar="N", help="gust force amplitude"
    )
    p.add_argument("--gust-period", type=SECONDS_POSITIVE, default=8.0, metavar="S")
    p.add_argument(
        "--signing-key", default=None, help="64 hex digits or a passphrase: sign every frame"
    )
    p.add_argument("--sysid", type=SYSTEM_ID, default=1)
    p.add_argument("--allow-remote", action="store_true", help="allow non-loopback addresses")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.set_defaults(func=run)


MAX_RATE_HZ = 1000.0
"""A telemetry stream faster than this is not a vehicle's (and would never end)."""


def _rates(items: list[str]) -> dict[str, float]:
    from uav_energy.sim.telemetry import DEFAULT_RATES_HZ

    out: dict[str, float] = {}
    for item in items:
        name, _, hz = item.partition("=")
        name = name.strip().upper()
        if name not in DEFAULT_RATES_HZ:
            raise InputError(
                f"--rate {item!r}: unknown message (known: {', '.join(DEFAULT_RATES_HZ)})"
            )
        try:
            out[name] = float(hz)
        except ValueError:
            raise InputError(f"--rate {item!r}: rate must be a number of Hz") from None
        if not (0 <= out[name] <= MAX_RATE_HZ):
            raise InputError(f"--rate {item!r}: rate must be 0 to {MAX_RATE_HZ:g} Hz")
    return out


def run(args: argparse.Namespace) -> int:
    from uav_energy.logfile.writer import LogWriter
    from uav_energy.mavlink.connection import signing_key_from
    from uav_energy.missions.builtin import load_mission_source
    from uav_energy.sim.faults import FaultConfig
    from uav_energy.sim.flight import SimOptions
    from uav_energy.sim.perturb import perturbed_vehicle
    from uav_energy.sim.vehicle import SyntheticVehicle, VehicleConfig

    check_outputs({"--record": args.record}, [args.profile, args.mission])
    stop = install_stop_handlers()
    vehicle = perturbed_vehicle(vehicle_from(args), args.perturb, args.seed)
    source = load_mission_source(args.mission)
    mission = source.mission
    for note in source.notes:
        print(f"sim: note: {note}", file=sys.stderr)
    try:
        faults = FaultConfig(
            loss=args.loss,
            duplicate=args.duplicate,
            reorder=args.reorder,
            dropout_start_s=args.dropout_at if args.dropout else None,
            dropout_s=args.dropout,
            seed=args.seed,
        )
    except ValueError as err:
        raise InputError(str(err)) from None
    options = SimOptions(
        physics_dt_s=args.physics_dt,
        motor_lag_s=args.motor_lag,
        current_mode=args.current_mode,
        pack_count=args.packs,
        gust_amplitude_n=args.gusts,
        gust_period_s=args.gust_period,
        seed=args.seed,
    )
    config = VehicleConfig(
        connect=args.connect,
        speed=args.speed,
        duration_s=args.duration,
        record=args.record,
        system_id=args.sysid,
        rates_hz=_rates(args.rate),
        pole_pairs=(args.pole_pairs,) * 4,
        rpm_noise_rad_s=args.rpm_noise,
        seed=args.seed,
        signing_key=signing_key_from(args.signing_key) if args.signing_key else None,
        allow_remote=args.allow_remote,
        faults=faults,
        perturb_fraction=args.perturb,
    )
    sim = SyntheticVehicle(vehicle, mission, options, config, items=source.items)
    progress = Progress(enabled=not args.quiet)

    def show(s) -> None:
        fill = sim.encoder.fill_pct(s.packs[max(s.active_pack, 0)])
        progress.update(
            f"sim t={s.time_s:7.1f} s  {s.phase:<6} wp {s.target_index + 1}/{len(mission.waypoints)}"
            f"  I={s.discharge_current_a:6.1f} A  y1={fill:5.1f}%",
            s.time_s,
        )

    # the recording is written beside its name and put in place once finished
    pending = PendingFile(args.record, keep_on_error=True) if args.record else None
    writer_cm = (
        LogWriter(
            pending.partial,
            source="uav-energy sim",
            metadata={"mission": mission.name, "vehicle": vehicle.name},
        )
        if pending is not None
        else nullcontext()
    )
    try:
        with writer_cm as writer:
            sim.writer = writer
            try:
                summary = sim.run(stop=stop, progress=show)
            except KeyboardInterrupt:
                summary = sim._summary(0.0)
            summary.mission_notes = source.notes
            sim.write_truth_summary(summary)
        if pending is not None:
            pending.commit()
    finally:
        progress.done()
        sim.link.close()
    if args.json:
        print(json.dumps(asdict(summary), indent=2))
    else:
        empty = "not reached" if summary.empty_time_s is None else f"{summary.empty_time_s:.2f} s"
        if summary.disarm_time_s is not None:
            empty += f", down and disarmed at {summary.disarm_time_s:.2f} s"
        if summary.mission_complete_time_s is not None:
            done = (
                f"mission complete at {summary.mission_complete_time_s:.2f} s, "
                f"{summary.mission_complete_charge_as:.1f} As drawn"
            )
        else:
            done = f"mission not complete: {summary.mission_incomplete_reason}"
        print(
            f"sim: {summary.sim_time_s:.1f} s simulated in {summary.wall_time_s:.1f} s; "
            f"{done}; pack empty at {empty}; {summary.frames_sent} frames sent, "
            f"{summary.received} received, {summary.rejected_input} rejected"
            + (f"; recorded {summary.record}" if summary.record else "")
        )
    return 0
