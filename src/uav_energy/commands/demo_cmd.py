"""`uav-energy demo`: the synthetic vehicle and the live monitor in one command.

The monitor's UDP listener is opened first, on a free loopback port (so the vehicle's first
heartbeat is not lost); the synthetic vehicle then flies the mission in a background
thread, sending to that port as an autopilot sends to a ground station. On a terminal the
live dashboard shows the flight; without one (CI, ``make demo </dev/null``) the monitor runs
headless for ``--duration`` wall seconds and prints a summary: what it received, what it
predicts, and the predicted flight time against the truth (the simulator's empty time, or,
when the pack has not emptied yet, the same mission flown to the end by the flight engine).
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time
from contextlib import nullcontext
from dataclasses import asdict, dataclass, field
from typing import Any

from uav_energy.commands.arguments import SECONDS_POSITIVE, SEED, file_path, number
from uav_energy.commands.common import (
    add_profile_arg,
    install_stop_handlers,
    interactive,
    vehicle_from,
)

INTERACTIVE_SPEED = 10.0
HEADLESS_SPEED = 20.0
TRUTH_LIMIT_S = 24 * 3600.0
JOIN_TIMEOUT_S = 5.0


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser(
        "demo",
        help="fly the synthetic vehicle and watch it on the live dashboard, in one command",
        description="Starts the synthetic vehicle (survey mission) on a free loopback UDP port and "
        "monitors it live: the dashboard on a terminal, else a headless run and a summary.",
    )
    p.add_argument(
        "--mission", default="survey", help="a .plan or .toml file, or a built-in: paper, survey"
    )
    add_profile_arg(p)
    p.add_argument(
        "--speed",
        type=number(0, lo_open=True),
        default=None,
        help=f"x real time (default {INTERACTIVE_SPEED:g} with the dashboard, "
        f"{HEADLESS_SPEED:g} headless)",
    )
    p.add_argument(
        "--duration",
        type=SECONDS_POSITIVE,
        default=20.0,
        metavar="S",
        help="headless: stop after S wall seconds (default %(default)s)",
    )
    p.add_argument("--headless", action="store_true", help="no dashboard, even on a terminal")
    p.add_argument(
        "--export",
        type=file_path,
        default=None,
        metavar="FILE.mcap",
        help="export predictions to MCAP (the dashboard's `e` toggles it)",
    )
    p.add_argument("--seed", type=SEED, default=0)
    p.add_argument("--json", action="store_true", help="headless: print the summary as JSON")
    p.set_defaults(func=run)


@dataclass
class DemoSummary:
    mission: str
    speed: float
    wall_time_s: float
    sim_time_s: float
    frames: int
    samples: int
    predictions: int
    mission_downloaded: bool
    remaining_flight_time_s: float | None
    remaining_band_s: tuple[float, float] | None
    state_of_charge: float | None
    data_status: str | None
    energy_status: str | None
    predicted_flight_time_s: float | None
    truth_flight_time_s: float | None
    truth_from: str
    error_pct: float | None
    alerts: list[dict[str, Any]] = field(default_factory=list)
    rejects: dict[str, int] = field(default_factory=dict)


def run(args: argparse.Namespace) -> int:
    from uav_energy.errors import InputError
    from uav_energy.estimator.config import MonitorConfig
    from uav_energy.estimator.monitor import EnergyMonitor
    from uav_energy.mavlink.decode import Decoder
    from uav_energy.missions.builtin import load_mission_source
    from uav_energy.outputs import check_outputs
    from uav_energy.sim.flight import SimOptions
    from uav_energy.sim.vehicle import SyntheticVehicle, VehicleConfig
    from uav_energy.sources.live import LiveSource

    check_outputs({"--export": args.export}, [args.profile, args.mission])
    headless = args.headless or not interactive()
    speed = (
        args.speed
        if args.speed is not None
        else (HEADLESS_SPEED if headless else INTERACTIVE_SPEED)
    )
    if not speed > 0:
        raise InputError(f"--speed must be > 0 for the demo, got {speed!r}")
    if not args.duration > 0:
        raise InputError(f"--duration must be > 0 s, got {args.duration!r}")
    vehicle = vehicle_from(args)
    source_file = load_mission_source(args.mission)
    mission = source_file.mission
    options = SimOptions(seed=args.seed)
    stop = install_stop_handlers() if headless else threading.Event()

    # listen first: the vehicle's first heartbeat then finds the socket open
    source = LiveSource("udpin:127.0.0.1:0", decoder=Decoder(pole_pairs=1))
    port = source.link.conn.port.getsockname()[1]  # the free port the OS gave the listener
    sim = SyntheticVehicle(
        vehicle,
        mission,
        options,
        VehicleConfig(connect=f"udpout:127.0.0.1:{port}", speed=speed, seed=args.seed),
        items=source_file.items,  # the file's own items: MISSION_CURRENT names the file's seqs
    )
    sim_thread = threading.Thread(
        target=sim.run, kwargs={"stop": stop}, name="uav-energy-demo-sim", daemon=True
    )
    monitor = EnergyMonitor(MonitorConfig(vehicle=vehicle, mission=mission))
    title = f"demo: {mission.name} at {speed:g}x on udp 127.0.0.1:{port}"
    wall0 = time.monotonic()
    sim_thread.start()
    try:
        if not headless:
            from uav_energy.dashboard.app import run_live_app

            return run_live_app(
                source,
                monitor,
                title=title,
                export_path=args.export,
                export_now=args.export is not None,
            )
        summary = _headless(
            args, source, monitor, sim, stop, speed, wall0, vehicle, mission, options
        )
    finally:
        stop.set()
        sim_thread.join(JOIN_TIMEOUT_S)
        sim.link.close()
        source.close()
    if args.json:
        print(json.dumps(asdict(summary), indent=2, default=str))
    else:
        print_summary(summary)
    if not summary.frames:
        print(
            f"uav-energy: error: no frame from the vehicle arrived in {summary.wall_time_s:.1f} s "
            "(hint: give a longer --duration)",
            file=sys.stderr,
        )
        return 1
    return 0


def _headless(
    args: argparse.Namespace,
    source: Any,
    monitor: Any,
    sim: Any,
    stop: threading.Event,
    speed: float,
    wall0: float,
    vehicle: Any,
    mission: Any,
    options: Any,
) -> DemoSummary:
    from uav_energy.pipeline import run_live
    from uav_energy.sinks.export import PredictionExporter

    exporter = PredictionExporter(args.export, source="uav-energy demo") if args.export else None
    with exporter or nullcontext():
        live = run_live(source, monitor, exporter=exporter, duration_s=args.duration, stop=stop)
    stop.set()  # the vehicle stops too, before the truth is computed
    sim_time = sim.last_sample.time_s
    truth, truth_from = sim.engine.empty_time_s, "the simulator (the pack emptied during the demo)"
    if truth is None:
        from uav_energy.sim.flight import fly_to_empty

        truth = fly_to_empty(vehicle, mission, options, TRUTH_LIMIT_S)
        truth_from = "the flight engine flying the same mission to the end"
    p = monitor.latest
    predicted = None if p is None else p.predicted_flight_end_s
    band = (
        None
        if p is None or p.remaining_flight_time_band_s is None
        else (p.remaining_flight_time_band_s.low, p.remaining_flight_time_band_s.high)
    )
    err = None if predicted is None or not truth else 100.0 * (predicted - truth) / truth
    return DemoSummary(
        mission=mission.name,
        speed=speed,
        wall_time_s=time.monotonic() - wall0,
        sim_time_s=sim_time,
        frames=live.frames,
        samples=live.samples,
        predictions=live.predictions,
        mission_downloaded=live.mission_downloaded,
        remaining_flight_time_s=None if p is None else p.remaining_flight_time_s,
        remaining_band_s=band,
        state_of_charge=None if p is None else p.state_of_charge,
        data_status=None if p is None else p.data_status,
        energy_status=None if p is None else p.energy_status,
        predicted_flight_time_s=predicted,
        truth_flight_time_s=truth,
        truth_from=truth_from,
        error_pct=err,
        alerts=[
            {"elapsed_s": a.elapsed_s, "severity": a.severity, "message": a.message}
            for a in monitor.alerts
        ],
        rejects=live.rejects,
    )


def _s(v: float | None, digits: int = 1) -> str:
    return "n/a" if v is None else f"{v:.{digits}f} s"


def print_summary(s: DemoSummary, stream: Any = None) -> None:
    out = stream or sys.stdout
    band = (
        ""
        if s.remaining_band_s is None
        else f" (90% band {s.remaining_band_s[0]:.0f}..{s.remaining_band_s[1]:.0f} s)"
    )
    err = "" if s.error_pct is None else f" ({s.error_pct:+.2f}%)"
    rows = [
        (
            "demo",
            f"synthetic vehicle flying '{s.mission}' at {s.speed:g}x, monitored live over UDP",
        ),
        ("wall time / flight time", f"{s.wall_time_s:.1f} s / {s.sim_time_s:.1f} s"),
        ("frames / samples / predictions", f"{s.frames} / {s.samples} / {s.predictions}"),
        ("mission", "downloaded from the vehicle" if s.mission_downloaded else "not downloaded"),
        ("data / energy status", f"{s.data_status or 'no data'} / {s.energy_status or 'unknown'}"),
        ("remaining flight time", _s(s.remaining_flight_time_s) + band),
        (
            "state of charge",
            "n/a" if s.state_of_charge is None else f"{100 * s.state_of_charge:.1f} %",
        ),
        ("predicted flight time", _s(s.predicted_flight_time_s) + err),
        ("true flight time", _s(s.truth_flight_time_s) + f" (from {s.truth_from})"),
    ]
    rows += [
        (f"alert at {a['elapsed_s']:.1f} s", f"[{a['severity']}] {a['message']}") for a in s.alerts
    ]
    rows += [("rejected: " + k, str(v)) for k, v in s.rejects.items()]
    width = max(len(k) for k, _ in rows)
    for k, v in rows:
        print(f"{k:<{width}}  {v}", file=out)
