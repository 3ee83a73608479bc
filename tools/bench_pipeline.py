#!/usr/bin/env python3
"""Benchmark of a whole replay against the standard tools, as whole processes.

1. Makes (once, cached in --work) one-hour flights of the synthetic vehicle (the survey, then
   loitering, on packs six times Table I's so it lasts): one at the simulator's default rates
   (ESC telemetry at 10 Hz) and one with ESC telemetry at 50 Hz; the vehicle's profile as a
   TOML file for ``--profile``.
2. Times, from spawn to exit, as separate processes in turn (baseline, ours, baseline, ours,
   ... so the machine's noise hits both):
   - the standard-tools baseline: a process that reads the file with the mcap library's
     reader (``mcap.reader.make_reader``) and parses every frame with pymavlink, nothing else;
   - ours: ``uav-energy replay LOG --headless --export P --profile VEHICLE``;
   - the old baseline (the one this bench used before, in a process of its own): the same
     read and parse plus our decoder to samples, on the 50 Hz log.
   It prints the ratio baseline time / our time (>= 1.0: the replay is at least as fast as
   reading the file with the standard tools) for each log, best-of (the best time of each)
   and the median of the rounds' own ratios.
3. ``--memory``: peak memory (ru_maxrss of the child) of our process over the one-hour
   default-rate log and over a --long-hours log (the hour's raw frames repeated with
   shifted times): it must stay flat.

``--quick``: a 10-minute default-rate log, 2 rounds (a smoke test). Machines are noisy: read
the ratios, not the seconds. Usage:
  python tools/bench_pipeline.py [--work out/bench] [--rounds 3] [--quick]
                                 [--memory [--long-hours 10]]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
UAV_ENERGY = [sys.executable, "-m", "uav_energy"]


def big_vehicle():  # type: ignore[no-untyped-def]
    from uav_energy.model.params import PHANTOM2_E300

    return replace(PHANTOM2_E300, battery=replace(PHANTOM2_E300.battery, capacity_as=6 * 36000.0))


def make_flight_log(path: Path, duration_s: float, rates_hz: dict[str, float] | None) -> None:
    """The survey then loitering, ``duration_s`` of it, at the simulator's default rates
    (``rates_hz`` None) or with the given ones, recorded as fast as it computes."""
    from uav_energy.logfile.writer import LogWriter
    from uav_energy.missions import load_mission
    from uav_energy.sim.flight import SimOptions
    from uav_energy.sim.vehicle import SyntheticVehicle, VehicleConfig

    sim = SyntheticVehicle(
        big_vehicle(),
        load_mission("survey"),
        SimOptions(),
        VehicleConfig(
            connect="udpout:127.0.0.1:9",
            speed=0.0,
            duration_s=duration_s,
            start_unix_s=1.8e9,
            rates_hz=rates_hz,
        ),
    )
    t0 = time.perf_counter()
    tmp = path.with_name(path.name + ".part")
    with LogWriter(tmp, source="tools/bench_pipeline.py", metadata={"mission": "survey"}) as w:
        sim.writer = w
        sim.run(
            progress=lambda s: print(
                f"\r  making {path.name}: {s.time_s:6.0f} s", end="", file=sys.stderr
            ),
            progress_every_s=60.0,
        )
    sim.link.close()
    tmp.replace(path)
    print(f"\r  made {path} in {time.perf_counter() - t0:.0f} s", file=sys.stderr)


def make_long_log(hour: Path, path: Path, hours: int) -> None:
    """``hours`` copies of ``hour``'s raw frames, one after the other in log time."""
    from uav_energy.logfile.reader import LogReader
    from uav_energy.logfile.writer import LogWriter
    from uav_energy.mavlink.frames import FrameParser

    parser = FrameParser()
    frames = []
    with LogReader(hour) as r:
        t0 = r.summary().start_log_time_ns or 0
        for t, fr in r.frames():
            frames.append((t - t0, fr))
    span = frames[-1][0] + 10_000_000
    tmp = path.with_name(path.name + ".part")
    with LogWriter(
        tmp, source="tools/bench_pipeline.py (repeated)", metadata={"mission": "survey"}
    ) as w:
        for h in range(hours):
            for dt, fr in frames:
                for m in parser.parse(fr):
                    t = t0 + h * span + dt
                    w.write_mavlink(fr, m, t, decoded=False, publish_time_ns=t)
    tmp.replace(path)


# --- the children: each runs in a process of its own ---------------------------------------


def baseline_child(path: str) -> None:
    """The standard tools and nothing else: the mcap library's reader over the raw channel,
    pymavlink (the ardupilotmega dialect, MAVLink 2) parsing every frame."""
    os.environ.setdefault("MAVLINK20", "1")
    from mcap.reader import make_reader
    from pymavlink.dialects.v20 import ardupilotmega

    mav = ardupilotmega.MAVLink(None)
    mav.robust_parsing = True
    n = 0
    with open(path, "rb") as f:
        for _schema, _channel, message in make_reader(f).iter_messages(topics=["/mavlink/raw"]):
            n += len(mav.parse_buffer(message.data) or ())
    print(json.dumps({"messages": n}))


def old_baseline_child(path: str) -> None:
    """The baseline this bench used before: the same read and parse, plus our decoder to
    samples (``FrameParser(fast=False)`` is pymavlink on every frame)."""
    from mcap.reader import make_reader

    from uav_energy.mavlink.decode import Decoder
    from uav_energy.mavlink.frames import FrameParser

    parser, decoder = FrameParser(fast=False), Decoder()
    n = 0
    with open(path, "rb") as f:
        for _schema, _channel, message in make_reader(f).iter_messages(topics=["/mavlink/raw"]):
            for m in parser.parse(message.data):
                decoder.decode(m, message.log_time)
                n += 1
    print(json.dumps({"messages": n}))


# --- timing whole processes ----------------------------------------------------------------


@dataclass(frozen=True)
class ProcessRun:
    """One child process, from spawn to exit."""

    wall_s: float
    cpu_s: float  # user + system of the child
    peak_rss_mb: float  # the child's ru_maxrss
    stdout: str


def run_process(argv: list[str], env: dict[str, str]) -> ProcessRun:
    """Spawns ``argv`` and waits for it with ``os.wait4``: that child's own resource use
    (RUSAGE_CHILDREN would mix all the children waited for so far)."""
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        t0 = time.perf_counter()
        p = subprocess.Popen(argv, stdout=out, stderr=err, env=env)
        _, status, usage = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t0
        p.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        stdout, stderr = out.read().decode(errors="replace"), err.read().decode(errors="replace")
    if p.returncode != 0:
        raise SystemExit(
            f"bench_pipeline: {' '.join(argv)} exited with {p.returncode}: {stderr.strip()[-500:]}"
        )
    return ProcessRun(wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024, stdout)


def child_env() -> dict[str, str]:
    """This process's environment, with the package this bench runs from first on the path
    (a worktree's ``src``, not an installed copy)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        p for p in (str(ROOT / "src"), env.get("PYTHONPATH", "")) if p
    )
    return env


def ours_argv(log: Path, export: Path, vehicle: Path) -> list[str]:
    return [
        *UAV_ENERGY,
        "replay",
        str(log),
        "--headless",
        "--export",
        str(export),
        "--profile",
        str(vehicle),
    ]


def me(child: str, log: Path) -> list[str]:
    return [sys.executable, str(Path(__file__).resolve()), child, str(log)]


def ratios(base: list[float], ours: list[float]) -> tuple[float, float, list[float]]:
    """best-of ratio (best baseline time / our best time), the median of the rounds' own
    ratios, and those ratios sorted."""
    per_round = sorted(b / o for b, o in zip(base, ours, strict=True))
    return min(base) / min(ours), statistics.median(per_round), per_round


def load_average() -> str:
    try:
        one, five, fifteen = os.getloadavg()
    except OSError:
        return "load n/a: os.getloadavg failed"
    return f"load average {one:.2f} / {five:.2f} / {fifteen:.2f} on {os.cpu_count()} cores"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--work", type=Path, default=ROOT / "out" / "bench", help="the log cache")
    ap.add_argument("--rounds", type=int, default=3, help="rounds, each baseline then ours")
    ap.add_argument("--quick", action="store_true", help="a 10-minute log, 2 rounds")
    ap.add_argument("--memory", action="store_true", help="peak RSS over 1 h and --long-hours")
    ap.add_argument("--long-hours", type=int, default=10)
    ap.add_argument("--baseline-child", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--old-baseline-child", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.baseline_child:
        baseline_child(args.baseline_child)
        return 0
    if args.old_baseline_child:
        old_baseline_child(args.old_baseline_child)
        return 0
    if args.rounds < 1:
        ap.error("--rounds must be >= 1")
    rounds = 2 if args.quick else args.rounds
    args.work.mkdir(parents=True, exist_ok=True)
    vehicle = args.work / "vehicle_6x.toml"
    if not vehicle.exists():
        from uav_energy.profile_file import dumps_profile

        vehicle.write_text(dumps_profile(big_vehicle()), encoding="utf-8")
    # (label, file, duration, rates): the logs, made once
    if args.quick:
        logs = [("default rates, 10 min", args.work / "flight_10min_default.mcap", 600.0, None)]
    else:
        logs = [
            ("default rates, 1 h", args.work / "flight_1h_default.mcap", 3600.0, None),
            (
                "ESC at 50 Hz, 1 h",
                args.work / "flight_1h_esc50hz.mcap",
                3600.0,
                {"ESC_TELEMETRY_1_TO_4": 50.0},
            ),
        ]
    for _label, path, duration, rates in logs:
        if not path.exists():
            make_flight_log(path, duration, rates)
    # the old baseline on the 50 Hz log (the one it was measured on), on the quick log in --quick
    old_on = logs[-1][1]
    env = child_env()
    export = args.work / "export_bench.mcap"
    times: dict[tuple[str, Path], list[ProcessRun]] = {}
    print(f"  {load_average()} at the start", file=sys.stderr)
    for i in range(rounds):
        print(f"  round {i + 1}/{rounds}", file=sys.stderr)
        for _label, path, _d, _r in logs:
            runs = [
                ("baseline", me("--baseline-child", path)),
                ("ours", ours_argv(path, export, vehicle)),
            ]
            if path == old_on:
                runs.append(("old baseline", me("--old-baseline-child", path)))
            for kind, argv in runs:
                times.setdefault((kind, path), []).append(run_process(argv, env))
    print(
        f"whole processes, spawn to exit; {rounds} rounds interleaved; {load_average()} at the end"
    )
    for label, path, _d, _r in logs:
        base = [r.wall_s for r in times[("baseline", path)]]
        ours = [r.wall_s for r in times[("ours", path)]]
        best, median, per_round = ratios(base, ours)
        n = json.loads(times[("baseline", path)][0].stdout)["messages"]
        print(
            f"{label} ({path.name}, {path.stat().st_size / 1e6:.1f} MB, {n} messages): "
            f"baseline (mcap reader + pymavlink) best {min(base):.2f} s, median "
            f"{statistics.median(base):.2f} s; ours best {min(ours):.2f} s, median "
            f"{statistics.median(ours):.2f} s"
        )
        print(
            f"  ratio baseline / ours: best-of {best:.2f}, median of rounds {median:.2f} "
            f"(rounds {', '.join(f'{r:.2f}' for r in per_round)}; goal >= 1.0)"
        )
        cpu_base = [r.cpu_s for r in times[("baseline", path)]]
        cpu_ours = [r.cpu_s for r in times[("ours", path)]]
        cpu_best, cpu_median, _ = ratios(cpu_base, cpu_ours)
        print(
            f"  the same in the children's CPU time (user + system; less disturbed by a busy "
            f"machine): baseline best {min(cpu_base):.2f} s, ours best {min(cpu_ours):.2f} s, "
            f"ratio best-of {cpu_best:.2f}, median {cpu_median:.2f}"
        )
        if path == old_on:
            old = [r.wall_s for r in times[("old baseline", path)]]
            o_best, o_median, o_rounds = ratios(old, ours)
            print(
                f"  old baseline (+ our decoder to samples) best {min(old):.2f} s: ratio "
                f"best-of {o_best:.2f}, median {o_median:.2f} "
                f"(rounds {', '.join(f'{r:.2f}' for r in o_rounds)})"
            )
    if args.memory:
        hour = logs[0][1]
        long = args.work / f"flight_{args.long_hours}h_default.mcap"
        if not long.exists():
            print(f"  making the {args.long_hours}-hour log ...", file=sys.stderr)
            make_long_log(hour, long, args.long_hours)
        for label, path in ((logs[0][0], hour), (f"{args.long_hours} h repeated", long)):
            r = run_process(ours_argv(path, export, vehicle), env)
            print(f"peak RSS of the replay, {label}: {r.peak_rss_mb:.1f} MB ({r.wall_s:.1f} s)")
    export.unlink(missing_ok=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
