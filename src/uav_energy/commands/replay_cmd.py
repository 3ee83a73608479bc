"""`uav-energy replay LOG`: replay a log through the monitor (dashboard, or --headless)."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Iterator
from contextlib import contextmanager, nullcontext
from dataclasses import asdict
from pathlib import Path

from uav_energy.commands.arguments import (
    FLIGHT,
    FLIGHT_HELP,
    SECONDS,
    SECONDS_POSITIVE,
    SPEED_FACTOR,
    file_path,
)
from uav_energy.commands.common import (
    Progress,
    add_field_map_arg,
    field_map_from,
    install_stop_handlers,
    interactive,
)
from uav_energy.commands.flight_rows import flight_rows, identity_rows
from uav_energy.commands.monitor_args import add_monitor_args, monitor_config
from uav_energy.errors import UavEnergyError, one_line
from uav_energy.estimator import load_source


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser(
        "replay", help="replay a log (.mcap, .tlog, .bin, .ulg, .bbl) through the monitor"
    )
    p.add_argument("log", type=file_path)
    p.add_argument("--flight", type=FLIGHT, default=None, metavar="N", help=FLIGHT_HELP)
    add_field_map_arg(p)
    p.add_argument("--headless", action="store_true", help="no dashboard: progress, then a summary")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument(
        "--speed", type=SPEED_FACTOR, default=0.0, help="x real time; 0 = as fast as possible"
    )
    p.add_argument(
        "--start", type=SECONDS, default=None, metavar="S", help="start S seconds into the log"
    )
    p.add_argument(
        "--end",
        type=SECONDS_POSITIVE,
        default=None,
        metavar="S",
        help="stop S seconds into the log",
    )
    add_monitor_args(p)
    p.set_defaults(func=run)


def _fmt(v: object, unit: str = "", digits: int = 1, why: str | None = None) -> str:
    if v is None:
        return f"n/a: {why}" if why else "n/a"
    if isinstance(v, float):
        return f"{v:.{digits}f}{unit}"
    return f"{v}{unit}"


def print_summary(s, stream=None) -> None:  # type: ignore[no-untyped-def]
    na = s.not_available
    rows = [
        ("log", s.source + (f" (imported from {s.imported_from})" if s.imported_from else "")),
        ("log duration", _fmt(s.log_duration_s, " s")),
        (
            "load from",
            f"{s.load_source}: {load_source.WHY.get(s.load_source, '')}"
            + (f"; {s.load_note}" if s.load_note else ""),
        ),
        ("frames / samples / predictions", f"{s.frames} / {s.samples} / {s.predictions}"),
        ("charge used (model)", _fmt(s.consumed_model_as, " As", why=na.get("consumed_model_as"))),
        (
            "charge used (measured)",
            _fmt(s.consumed_measured_as, " As", why=na.get("consumed_measured_as")),
        ),
        (
            "model - measured charge",
            _fmt(s.consumed_error_as, " As", why=na.get("consumed_error_as")),
        ),
        (
            "model - measured current, mean",
            _fmt(s.current_error_mean_a, " A", 2, why=na.get("current_error_mean_a")),
        ),
        (
            "model - measured current, max |.|",
            _fmt(s.current_error_max_abs_a, " A", 2, why=na.get("current_error_max_abs_a")),
        ),
        (
            "flight time until empty (truth)",
            _fmt(s.truth_empty_time_s, " s", why=na.get("truth_empty_time_s")),
        ),
        (
            "empty according to the monitor",
            _fmt(s.monitor_empty_time_s, " s", why=na.get("monitor_empty_time_s")),
        ),
    ]
    rows.extend(flight_rows(s))
    for k, v in s.predicted_end_at.items():
        err = s.predicted_end_error_pct.get(k)
        rows.append(
            (
                f"predicted flight time at {k}",
                _fmt(v, " s", why=na.get(f"predicted_end_at.{k}"))
                + (f" ({err:+.2f}%)" if err is not None else ""),
            )
        )
    rows.append(
        (
            "max |error| from 20% on",
            _fmt(
                s.max_abs_error_pct_after_20pct,
                " %",
                2,
                why=na.get("max_abs_error_pct_after_20pct"),
            ),
        )
    )
    last = s.last
    if s.warm_up_s:
        rows.insert(
            2,
            (
                "window",
                f"from {s.warm_up_s:g} s (the {s.warm_up_s:g} s before it run through the "
                "monitor first, so the window starts from the vehicle's state there)",
            ),
        )
    if last:
        rows.append(
            (
                "remaining at the end",
                _fmt(
                    last.get("remaining_flight_time_s"),
                    " s",
                    why=na.get("last.remaining_flight_time_s"),
                ),
            )
        )
        rows.append(
            (
                "data / energy status at the end",
                f"{last.get('data_status')} / {last.get('energy_status')}",
            )
        )
        feasible = last.get("mission_feasible")
        rows.append(
            (
                "mission feasible / margin",
                f"{feasible} / {_fmt(last.get('mission_margin_s'), ' s')}"
                if feasible is not None
                else f"n/a: {s.verdict_note or 'not priced'}",
            )
        )
    elif s.verdict_note:
        rows.append(("mission feasible / margin", f"n/a: {s.verdict_note}"))
    if s.vehicle_low_s is not None:
        rows.append(("vehicle reported its battery low", f"at {s.vehicle_low_s:.1f} s"))
        for k, r in s.reserve_predicted.items():
            got = r["predicted_s"]
            rows.append(
                (
                    f"predicted reserve at {k} of it",
                    "n/a: no prediction by then"
                    if got is None
                    else f"{got:.1f} s ({r['error_pct']:+.2f}%)",
                )
            )
    if s.reserve:
        rows.append(("reserve per pack", f"{s.reserve['as']:.0f} As: {s.reserve['origin']}"))
        if s.reserve["failsafe"]:
            rows.append(
                (
                    "vehicle's failsafe parameters",
                    ", ".join(f"{k} = {v:g}" for k, v in s.reserve["failsafe"].items()),
                )
            )
    rows.extend(identity_rows(s))
    rows.extend(_model_rows(s.model_fit))
    for a in s.alerts:
        rows.append((f"alert at {a['elapsed_s']:.1f} s", f"[{a['severity']}] {a['message']}"))
    # every row keeps its label: a reader of the summary splits "label  value"
    for warning in s.import_warnings[:5]:
        rows.append(("import warning", warning))
    for problem in s.import_problems[:5]:
        rows.append(("log damage", problem))
    if len(s.import_problems) > 5:
        rows.append(
            ("log damage", f"... {len(s.import_problems) - 5} more (uav-energy import LOG)")
        )
    for k, v in s.rejects.items():
        rows.append(("rejected: " + k, str(v)))
    if s.problem:
        rows.append(("problem", s.problem))
    width = max(len(k) for k, _ in rows)
    out = stream if stream is not None else sys.stdout
    for k, v in rows:
        print(one_line(f"{k:<{width}}  {v}"), file=out)  # a log's name may hold a newline


def _model_rows(fit: dict | None) -> list[tuple[str, str]]:  # type: ignore[type-arg]
    """The learnt vehicle, in the summary: what was learnt and how sure, against the
    profile."""
    if fit is None:
        return [("vehicle", "the profile's (--adapt off)")]
    rows = [("vehicle learnt", fit["note"])]
    cur = fit.get("current")
    if cur:
        named = dict(
            zip(
                cur["names"],
                zip(cur["values"], cur["sigmas"], cur["prior"], strict=False),
                strict=False,
            )
        )
        v, sd, prior = named["avionics_a"]
        rows.append(("avionics current", f"{v:.2f} +- {sd:.2f} A (profile {prior:.2f} A)"))
        rms = cur.get("residual_rms_a")
        if rms is not None:
            rows.append(("model - measured current, now", f"{rms:.2f} A rms"))
    pack = fit.get("pack")
    if pack:
        rows.append(
            (
                "drawable charge per pack",
                f"{pack['drawable_as']:.0f} +- {pack['drawable_sigma_as']:.0f} As "
                f"(prior {pack['prior_drawable_as']:.0f} As: {pack['prior_source']})",
            )
        )
    return rows


@contextmanager
def _named_as(log: Path, mcap_path: Path, imported_from: str | None) -> Iterator[None]:
    """An error about the temporary import of ``log`` names ``log``, the file the user gave."""
    try:
        yield
    except UavEnergyError as err:
        if imported_from is None or str(mcap_path) not in str(err):
            raise
        err.args = (str(err).replace(str(mcap_path), str(log)), *err.args[1:])
        raise


def _settle_export(exporter, summary) -> Path | None:  # type: ignore[no-untyped-def]
    """Put the export in place only for a run that did its work (or was stopped by the
    user: what it wrote is a finished file). A damaged log's export stays under its
    temporary name (returned); a run that predicted nothing leaves no file. An older file
    at the target is left as it was in both cases."""
    if exporter is None or summary.interrupted:
        return None
    if summary.problem:
        return exporter.keep_partial()
    if summary.nothing_done:
        exporter.discard()
    return None


def run(args: argparse.Namespace) -> int:
    from uav_energy.estimator.monitor import EnergyMonitor
    from uav_energy.logfile.reader import LogReader
    from uav_energy.outputs import check_outputs
    from uav_energy.pipeline import open_log, replay_log
    from uav_energy.sinks.export import PredictionExporter
    from uav_energy.sources.replay import check_system

    check_outputs(
        {"--export": args.export, "--profile-out": args.profile_out},
        [args.log, args.profile, args.mission, args.field_map],
    )
    field_map = field_map_from(args)
    stop = install_stop_handlers()
    mcap_path, imported_from = open_log(args.log, flight=args.flight, field_map=field_map)
    with LogReader(mcap_path) as r:
        mission_name = r.summary().metadata.get("mission")
        system_known = check_system(args.log, r, args.sysid)  # before any replay
    config = monitor_config(args, mission_name)
    if not args.headless and interactive():
        from uav_energy.dashboard.app import run_replay_dashboard

        return run_replay_dashboard(mcap_path, config, args)
    progress = Progress(enabled=not args.json)
    monitor = EnergyMonitor(config)

    def show(frac: float) -> None:
        if not system_known and not monitor.counters.samples:
            return  # a --sysid not seen up front: no bar until it is heard from
        bar = "#" * int(frac * 40)
        progress.update(
            f"replay [{bar:<40}] {100 * frac:5.1f}%", frac * 100, plain_every=25, final=frac >= 1
        )

    exporter = (
        PredictionExporter(
            args.export,
            source="uav-energy replay",
            copy_input=args.copy_input,
            metadata={"input": str(args.log)},
        )
        if args.export
        else None
    )
    try:
        with exporter or nullcontext(), _named_as(args.log, mcap_path, imported_from):
            summary = replay_log(
                mcap_path,
                config,
                monitor=monitor,
                speed=args.speed,
                start_s=args.start,
                end_s=args.end,
                exporter=exporter,
                progress=show,
                stop=stop,
            )
            kept = _settle_export(exporter, summary)
    finally:
        progress.done()
    summary.source = str(args.log)
    summary.imported_from = imported_from
    if args.profile_out is not None and summary.predictions and not summary.problem:
        from uav_energy.commands.common import write_learnt_profile

        write_learnt_profile(args.profile_out, monitor)
    if args.json:
        print(json.dumps(asdict(summary), indent=2, default=str))
    else:
        print_summary(summary)
    if summary.import_problems and not args.json:
        n = len(summary.import_problems)
        print(
            one_line(
                f"uav-energy: warning: {args.log}: the log is damaged ({n} place"
                f"{'s' if n > 1 else ''}; first: {summary.import_problems[0]}): the replay "
                "covers what could be read"
            ),
            file=sys.stderr,
        )
    if summary.interrupted:
        print(one_line(f"uav-energy: {summary.problem}"), file=sys.stderr)
        return 130
    if summary.problem:
        where = f"; the export of what was read is kept as {kept}" if kept else ""
        print(one_line(f"uav-energy: error: {summary.problem}{where}"), file=sys.stderr)
        return 2
    if summary.nothing_done:
        print(one_line(f"uav-energy: error: {summary.nothing_done}"), file=sys.stderr)
        return 1
    return 0
