#!/usr/bin/env python3
"""Benchmark of the monitor's replay pipeline on a one-hour synthetic flight.

1. Makes (once, cached in --work) a one-hour flight of the synthetic vehicle with ESC
   telemetry at 50 Hz: the survey, then loitering, on packs six times Table I's so it lasts.
2. In one process, times the bare read-and-decode of that file with the standard tools (the
   mcap library's reader + pymavlink parse + our decoder to samples), the pipeline's own
   read-and-decode (the replay source: our chunk reader + the fast decoders, no monitor),
   and the whole pipeline (read + decode + monitor + MCAP export); reports the throughput
   ratio pipeline / bare (goal >= 0.8), pipeline / our read-and-decode, the cost of one
   prediction update (the pipeline with predictions every 0.1 s minus the same without),
   where the time goes, and how much time per prediction the goal leaves. Every run takes
   part in each of --repeats rounds, in turn; the best of each run is used.
3. Peak memory (ru_maxrss of a fresh subprocess) of the pipeline over the one-hour log, and
   over the first hour and the whole of a --long-hours log (the one-hour frames repeated
   with shifted times, raw channel only): it must stay flat.

Machines are noisy: read the ratios. Usage:
  python tools/bench_pipeline.py [--work out/bench] [--long-hours 10] [--skip-memory]
                                 [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def big_vehicle():  # type: ignore[no-untyped-def]
    from uav_energy.model.params import PHANTOM2_E300

    return replace(PHANTOM2_E300, battery=replace(PHANTOM2_E300.battery, capacity_as=6 * 36000.0))


def make_hour_log(path: Path) -> None:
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
            duration_s=3600.0,
            start_unix_s=1.8e9,
            rates_hz={"ESC_TELEMETRY_1_TO_4": 50.0},
        ),
    )
    t0 = time.perf_counter()
    with LogWriter(path, source="tools/bench_pipeline.py", metadata={"mission": "survey"}) as w:
        sim.writer = w
        sim.run(
            progress=lambda s: print(
                f"\r  making the one-hour log: {s.time_s:6.0f} s", end="", file=sys.stderr
            ),
            progress_every_s=60.0,
        )
    sim.link.close()
    print(f"\r  made {path} in {time.perf_counter() - t0:.0f} s", file=sys.stderr)


def make_long_log(hour: Path, path: Path, hours: int) -> None:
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
    with LogWriter(
        path, source="tools/bench_pipeline.py (repeated)", metadata={"mission": "survey"}
    ) as w:
        for h in range(hours):
            for dt, fr in frames:
                for m in parser.parse(fr):
                    w.write_mavlink(
                        fr, m, t0 + h * span + dt, decoded=False, publish_time_ns=t0 + h * span + dt
                    )


def bare(path: Path) -> tuple[int, float]:
    """The baseline: the standard tools, read and decoded with nothing else. The mcap
    library's reader over the raw channel, pymavlink parsing every frame, our decoder to
    samples."""
    from mcap.reader import make_reader

    from uav_energy.mavlink.decode import Decoder
    from uav_energy.mavlink.frames import FrameParser

    parser, decoder = FrameParser(fast=False), Decoder()
    n = 0
    t0 = time.perf_counter()
    with open(path, "rb") as f:
        for _schema, _channel, message in make_reader(f).iter_messages(topics=["/mavlink/raw"]):
            for m in parser.parse(message.data):
                decoder.decode(m, message.log_time)
                n += 1
    return n, time.perf_counter() - t0


def read_decode_ours(path: Path) -> tuple[int, float]:
    """The pipeline's own read and decode (the replay source: our chunk reader, rotor
    frames decoded straight to samples, the fast frame decoder for the rest), with no
    monitor: what the estimate and the export add is the rest."""
    from uav_energy.sources.replay import ReplaySource

    n = 0
    t0 = time.perf_counter()
    src = ReplaySource(path)
    try:
        for item in src:
            n += 1
            _ = item.samples
    finally:
        src.close()
    return n, time.perf_counter() - t0


def pipeline(
    path: Path,
    export: Path | None,
    prediction_period_s: float = 0.1,
    end_s: float | None = None,
    adapt: bool | None = None,
) -> tuple[int, int, float]:
    from uav_energy.estimator.config import MonitorConfig
    from uav_energy.missions import load_mission
    from uav_energy.pipeline import replay_log
    from uav_energy.sinks.export import PredictionExporter

    cfg = MonitorConfig(
        vehicle=big_vehicle(),
        mission=load_mission("survey"),
        prediction_period_s=prediction_period_s,
        adapt=adapt,
    )
    t0 = time.perf_counter()
    if export is not None:
        with PredictionExporter(export, source="bench") as ex:
            s = replay_log(path, cfg, exporter=ex, end_s=end_s)
    else:
        s = replay_log(path, cfg, end_s=end_s)
    return s.frames, s.predictions, time.perf_counter() - t0


def _status_mb(field: str) -> float | None:
    """A memory figure of this process from /proc/self/status (Linux), in MB."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith(field + ":"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return None


def memory_child(path: str, end_s: float | None = None) -> None:
    frames, preds, secs = pipeline(Path(path), None, end_s=end_s)
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(
        json.dumps(
            {
                "frames": frames,
                "predictions": preds,
                "seconds": secs,
                "peak_rss_mb": peak_mb,
                # the log is memory-mapped: pages of it that were read count in RSS as
                # file-backed memory (RssFile), which the kernel can drop; a leak shows in
                # the anonymous memory (RssAnon)
                "rss_anon_mb": _status_mb("RssAnon"),
                "rss_file_mb": _status_mb("RssFile"),
            }
        )
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--work", type=Path, default=ROOT / "out" / "bench")
    ap.add_argument("--long-hours", type=int, default=10)
    ap.add_argument("--skip-memory", action="store_true")
    ap.add_argument(
        "--repeats", type=int, default=5, help="rounds of bare decode and pipeline (best of)"
    )
    ap.add_argument("--memory-child", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--memory-end-s", type=float, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.memory_child:
        memory_child(args.memory_child, args.memory_end_s)
        return 0
    args.work.mkdir(parents=True, exist_ok=True)
    hour = args.work / "flight_1h_esc50hz.mcap"
    if not hour.exists():
        make_hour_log(hour)
    # the bare decode and the whole pipeline alternately, --repeats times each: the best of
    # each is compared (the least disturbed by the rest of the machine), and each pair's
    # ratio shows the spread
    # the split's three runs (our read + decode; the pipeline without predictions and
    # export; with predictions, without export) take part in every round too
    bares, pipes, cpu_bares, cpu_pipes, ours, fews, alls = [], [], [], [], [], [], []
    offs: list[float] = []
    for i in range(args.repeats):
        print(
            f"  round {i + 1}/{args.repeats}: bare decode, the pipeline, the split", file=sys.stderr
        )
        c0 = time.process_time()
        n_bare, t = bare(hour)
        cpu_bares.append(time.process_time() - c0)
        bares.append(t)
        c0 = time.process_time()
        frames, preds, t = pipeline(hour, args.work / "export_1h.mcap")
        cpu_pipes.append(time.process_time() - c0)
        pipes.append(t)
        n_ours, t = read_decode_ours(hour)
        ours.append(t)
        _, preds_few, t = pipeline(hour, None, prediction_period_s=3600.0)
        fews.append(t)
        alls.append(pipeline(hour, None)[2])
        offs.append(pipeline(hour, None, adapt=False)[2])
    t_bare, t_pipe = min(bares), min(pipes)
    t_ours, t_few, t_all = min(ours), min(fews), min(alls)
    pairs = sorted(b / p for b, p in zip(bares, pipes, strict=True))
    per_prediction_ms = (t_all - t_few) / max(preds - preds_few, 1) * 1e3
    print(f"one-hour log: {frames} frames, {hour.stat().st_size / 1e6:.1f} MB")
    print(
        f"bare read+decode (mcap reader + pymavlink): {t_bare:7.2f} s  ({n_bare / t_bare:9.0f} msg/s)"
    )
    print(
        f"our read+decode (replay source): {t_ours:7.2f} s  ({n_ours / t_ours:9.0f} msg/s)"
        f"  = {t_bare / t_ours:.2f} x bare"
    )
    print(f"pipeline (decode+estimate+export): {t_pipe:7.2f} s  ({frames / t_pipe:9.0f} msg/s)")
    print(
        f"ratio pipeline / bare throughput: {t_bare / t_pipe:.2f}  (goal >= 0.8; best of "
        f"{args.repeats} each; the rounds' own ratios: "
        + ", ".join(f"{r:.2f}" for r in pairs)
        + f"; their median {statistics.median(pairs):.2f})"
    )
    print(
        f"the same in CPU time (what the process itself used): "
        f"{min(cpu_bares) / min(cpu_pipes):.2f}; rounds "
        + ", ".join(
            f"{r:.2f}" for r in sorted(b / p for b, p in zip(cpu_bares, cpu_pipes, strict=True))
        )
    )
    print(f"ratio pipeline / our read+decode: {t_ours / t_pipe:.2f}")
    print(
        f"per prediction update: {per_prediction_ms:.3f} ms ({preds} predictions, every 0.1 s of flight)"
    )
    print(f"pipeline without predictions or export / bare: {t_bare / t_few:.2f}")
    t_off = min(offs)
    print(
        f"the cost of learning the vehicle (--adapt on against off, no export): "
        f"{t_all - t_off:+.2f} s ({100 * (t_all - t_off) / t_off:+.1f}%); without it the "
        f"ratio would be {t_bare / (t_pipe - (t_all - t_off)):.2f}"
    )
    # where the time goes, and what the goal leaves for each prediction
    budget_us = (t_bare / 0.8 - t_few) / max(preds - preds_few, 1) * 1e6
    print(
        f"split: read+decode {t_ours:.2f} s, estimate {t_few - t_ours:.2f} s, "
        f"predictions {t_all - t_few:.2f} s, export {t_pipe - t_all:.2f} s"
    )
    print(
        f"prediction + export: {(t_pipe - t_few) / max(preds - preds_few, 1) * 1e6:.0f} us each; "
        f"the 0.8 goal leaves {budget_us:.0f} us each"
    )
    if not args.skip_memory:
        long = args.work / f"flight_{args.long_hours}h_esc50hz.mcap"
        if not long.exists():
            print(f"  making the {args.long_hours}-hour log ...", file=sys.stderr)
            make_long_log(hour, long, args.long_hours)
        # the long log is the hour's raw frames only, so its chunks hold more messages than
        # the hour's log (which also has decoded topics): compare it with its own first hour
        runs = (
            ("1-hour log", hour, None),
            (f"{args.long_hours}-hour log, first hour", long, 3600.0),
            (f"{args.long_hours}-hour log, all", long, None),
        )
        for label, path, end in runs:
            extra = [] if end is None else ["--memory-end-s", str(end)]
            out = subprocess.run(
                [sys.executable, __file__, "--memory-child", str(path), *extra],
                capture_output=True,
                text=True,
                check=True,
            )
            r = json.loads(out.stdout)
            print(
                f"peak RSS, {label}: {r['peak_rss_mb']:7.1f} MB  ({r['frames']} frames in {r['seconds']:.0f} s)"
                f"; at the end: anonymous {r['rss_anon_mb']} MB, mapped file {r['rss_file_mb']} MB"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
