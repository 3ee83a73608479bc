"""`uav-energy live`: monitor a live MAVLink stream (dashboard, or --headless)."""

from __future__ import annotations

import argparse
import json
import sys
from contextlib import nullcontext
from dataclasses import asdict

from uav_energy.commands.arguments import SECONDS_POSITIVE, nonempty
from uav_energy.commands.common import Progress, install_stop_handlers, interactive
from uav_energy.commands.monitor_args import add_monitor_args, monitor_config
from uav_energy.errors import one_line


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("live", help="monitor a live MAVLink stream (UDP/TCP/serial)")
    p.add_argument(
        "--connect",
        default="udpin:127.0.0.1:14550",
        help="pymavlink connection string; default %(default)s (listen like a ground station)",
    )
    p.add_argument(
        "--headless", action="store_true", help="no dashboard: a status line, then a summary"
    )
    p.add_argument(
        "--duration", type=SECONDS_POSITIVE, default=None, metavar="S", help="stop after S seconds"
    )
    p.add_argument(
        "--publish",
        type=nonempty,
        default=None,
        metavar="URL",
        help="send predictions to a ground station (e.g. udpout:127.0.0.1:14551)",
    )
    p.add_argument("--signing-key", default=None, help="require MAVLink 2 signing with this key")
    p.add_argument("--allow-remote", action="store_true", help="allow non-loopback addresses")
    p.add_argument("--no-mission-download", action="store_true", help="do not request the mission")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    add_monitor_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from uav_energy.commands.common import write_learnt_profile
    from uav_energy.estimator.estimate import Estimate
    from uav_energy.estimator.monitor import EnergyMonitor
    from uav_energy.mavlink.connection import signing_key_from
    from uav_energy.outputs import check_outputs
    from uav_energy.pipeline import run_live
    from uav_energy.sinks.base import Callback
    from uav_energy.sinks.export import PredictionExporter
    from uav_energy.sinks.publish import PredictionPublisher
    from uav_energy.sources.factory import open_live

    check_outputs(
        {"--export": args.export, "--profile-out": args.profile_out}, [args.profile, args.mission]
    )
    stop = install_stop_handlers()
    config = monitor_config(args)
    key = signing_key_from(args.signing_key) if args.signing_key else None
    if not args.headless and interactive():
        from uav_energy.dashboard.app import run_live_dashboard

        return run_live_dashboard(config, args, live_spec(args, config, key))
    source = open_live(live_spec(args, config, key))
    monitor = EnergyMonitor(config)
    publisher = None
    try:
        if args.publish:  # before anything is said or written: a bad address ends here
            publisher = PredictionPublisher(
                args.publish, system_id=args.sysid or 1, allow_remote=args.allow_remote
            )
    except BaseException:
        source.close()
        raise
    progress = Progress(enabled=not args.json)
    who = f"system {args.sysid}" if args.sysid else "the first vehicle"
    if not args.json:
        note(f"listening on {args.connect} for {who}; Ctrl-C to stop")
    waited = {"next": WAIT_NOTE_EVERY_S}

    def waiting(seconds: float) -> None:
        if seconds >= waited["next"]:
            waited["next"] += WAIT_NOTE_EVERY_S
            note(
                f"no heartbeat yet after {seconds:.0f} s on {args.connect}; is the vehicle "
                "(or `uav-energy sim --connect`) sending to this address?"
            )

    def show(e: Estimate) -> None:
        p = e.prediction
        rem = "n/a" if p.remaining_flight_time_s is None else f"{p.remaining_flight_time_s:7.1f} s"
        progress.update(
            f"live t={p.elapsed_s:7.1f} s  remaining {rem}  I={p.battery_current_a:6.1f} A  "
            f"SoC {100 * p.state_of_charge:5.1f}%  data {p.data_status}, energy {p.energy_status}",
            p.elapsed_s,
            plain_every=10,
        )

    try:
        exporter = (
            PredictionExporter(
                args.export,
                source="uav-energy live",
                copy_input=args.copy_input,
                metadata={"connect": args.connect},
            )
            if args.export
            else None
        )
        with exporter or nullcontext():
            summary = run_live(
                source,
                monitor,
                exporter=exporter,
                publisher=publisher,
                duration_s=args.duration,
                stop=stop,
                sinks=[Callback(show)],
                on_wait=None if args.json else waiting,
            )
            if exporter is not None and not summary.predictions:
                exporter.discard()  # nothing to keep: an older file there stays
    finally:
        progress.done()
        source.close()
        if publisher is not None:
            publisher.close()
    if args.profile_out is not None and summary.predictions:
        write_learnt_profile(args.profile_out, monitor)
    if args.json:
        print(json.dumps(asdict(summary), indent=2, default=str))
    else:
        last = summary.last
        rem = last.get("remaining_flight_time_s")
        print(
            f"live: {summary.frames} frames, {summary.predictions} predictions in "
            f"{summary.wall_time_s:.1f} s; mission "
            f"{'downloaded' if summary.mission_downloaded else 'not downloaded'}; remaining "
            f"{'n/a' if rem is None else f'{rem:.1f} s'}; data {last.get('data_status', 'no data')}, "
            f"energy {last.get('energy_status', 'unknown')}"
        )
    if not summary.frames:
        print(one_line(f"uav-energy: error: {_nothing_valid(args, summary)}"), file=sys.stderr)
        return 1
    if not summary.predictions:
        print(
            f"uav-energy: error: {summary.frames} frames arrived but none from {who}, so no "
            "prediction was made (hint: check --sysid)",
            file=sys.stderr,
        )
        return 1
    return 0


def _nothing_valid(args: argparse.Namespace, summary) -> str:  # type: ignore[no-untyped-def]
    """Why no frame came: nothing arrived at all, or what arrived was not MAVLink this link
    accepts (another protocol or port's traffic, a MAVLink version or signing mismatch)."""
    link = summary.link
    reads, size = link.get("datagrams_in", 0), link.get("bytes_in", 0)
    took = f"on {args.connect} in {summary.wall_time_s:.1f} s"
    if not reads:
        return (
            f"nothing arrived {took} (hint: check that the vehicle, or `uav-energy sim "
            "--connect`, sends to this address)"
        )
    unit = "datagrams" if args.connect.startswith("udp") else "reads"
    signed = link.get("bad_signature", 0)
    why = (
        f"; {signed} were unsigned or wrongly signed frames while --signing-key requires signing"
        if signed
        else ""
    )
    return (
        f"{reads} {unit} ({size} bytes) arrived {took}, but none was a valid MAVLink frame{why} "
        "(hint: check the port and the protocol (a MAVLink sender, not other traffic), "
        "MAVLink 1 vs 2, and signing: the same --signing-key as the vehicle, or none)"
    )


def live_spec(args: argparse.Namespace, config, key: bytes | None):  # type: ignore[no-untyped-def]
    """The live link the user asked for (``live``'s arguments)."""
    from uav_energy.sources.factory import LiveSpec

    return LiveSpec(
        connect=args.connect,
        pole_pairs=config.pole_pairs,
        system_id=args.sysid,
        allow_remote=args.allow_remote,
        signing_key=key,
        request_mission=not args.no_mission_download,
    )


WAIT_NOTE_EVERY_S = 5.0
"""While no heartbeat has arrived, a line every this many seconds says so."""


def note(text: str) -> None:
    print(f"live: {text}", file=sys.stderr, flush=True)
