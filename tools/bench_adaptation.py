#!/usr/bin/env python3
"""How well the monitor learns a vehicle that is not its profile (issue 17's acceptance).

For each seed: `uav-energy sim --mission survey --packs 2 --perturb F --seed N --record`
flies a vehicle drawn within +-F of the profile until it is empty; the log is replayed
through the monitor with the *unperturbed* profile (and the survey, which the log names).
At every prediction from 30% of the true flight on it records:

- the predicted flight end against the truth (/truth/summary's empty_time_s),
- whether the stated 90% band on the remaining flight time holds the truth,
- the current-only baseline at the same instant, as a flight stack computes it: the charge
  the packs report left (remaining % x the profile's drawable charge omega B, summed over
  the packs) over the 50 s average of the measured current.

Usage: python tools/bench_adaptation.py [--vehicles 20] [--perturb 0.15] [--adapt on|off]
       [--rotor-source auto|commands|current] [--plot FILE.png] [--json]

``--rotor-source current`` judges the current-only rung (the measured current drives the
packs; issue 18) on the same vehicles.

It also judges the mission's price: the monitor prices the rest of the survey with a reserve
of 0 (the bench's own config; the flight-end figures above do not depend on the reserve),
so the time the packs run dry along the rest of the mission is elapsed + the mission's
remaining time + its margin (``mission_end_*``: its error against the truth, from 30% on).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import subprocess
import sys
import tempfile
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

from mcap.reader import make_reader

from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.mavlink.decode import Decoder
from uav_energy.missions import load_mission
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.samples import BatterySample
from uav_energy.sources.replay import ReplaySource

FROM_FRACTION = 0.3
BASELINE_WINDOW_S = 50.0


@dataclass
class VehicleRun:
    seed: int
    truth_s: float
    errors_pct: list[float] = field(default_factory=list)
    baseline_pct: list[float] = field(default_factory=list)
    covered: list[bool] = field(default_factory=list)
    band_rel_width: list[float] = field(default_factory=list)
    fractions: list[float] = field(default_factory=list)
    mission_end_pct: list[float] = field(default_factory=list)
    mission_covered: list[bool] = field(default_factory=list)
    mission_band_rel_width: list[float] = field(default_factory=list)

    @property
    def worst_pct(self) -> float:
        return max(abs(e) for e in self.errors_pct)

    @property
    def baseline_worst_pct(self) -> float:
        return max(abs(e) for e in self.baseline_pct)

    @property
    def mean_abs_pct(self) -> float:
        return statistics.fmean(abs(e) for e in self.errors_pct)

    @property
    def baseline_mean_abs_pct(self) -> float:
        return statistics.fmean(abs(e) for e in self.baseline_pct)

    @property
    def not_worse(self) -> float:
        """Share of instants where |ours| <= |baseline|."""
        pairs = list(zip(self.errors_pct, self.baseline_pct, strict=True))
        return sum(abs(a) <= abs(b) + 1e-9 for a, b in pairs) / len(pairs)


def _seconds_to_a_crossing(run: VehicleRun) -> list[float]:
    """Per instant, the time to the nearest sign change of the baseline's error (inf if it
    never changes sign)."""
    t = [f * run.truth_s for f in run.fractions]
    cross = [
        0.5 * (t[k] + t[k + 1])
        for k in range(len(t) - 1)
        if (run.baseline_pct[k] < 0) != (run.baseline_pct[k + 1] < 0)
    ]
    if not cross:
        return [math.inf] * len(t)
    return [min(abs(x - c) for c in cross) for x in t]


def baseline_wins(runs: list[VehicleRun]) -> dict[str, object]:
    """Where the baseline beat the monitor, and why (issue 17 asks for every instant: this
    says with numbers what that asks). The baseline's error saw-tooths with the 50 s load
    average across the survey's legs and hovers and passes through zero; next to such a
    crossing it is exact by chance, and beating it there asks the monitor to be more exact
    than a lucky guess."""
    ours: list[float] = []
    theirs: list[float] = []
    near: list[float] = []
    everywhere: list[float] = []
    for r in runs:
        dist = _seconds_to_a_crossing(r)
        everywhere += dist
        for a, b, d in zip(r.errors_pct, r.baseline_pct, dist, strict=True):
            if abs(a) > abs(b) + 1e-9:
                ours.append(abs(a))
                theirs.append(abs(b))
                near.append(d)
    pooled = len(everywhere)

    def stats(xs: list[float]) -> dict[str, float | None]:
        finite = [x for x in xs if math.isfinite(x)]
        return {
            "median": statistics.median(finite) if finite else None,
            "max": max(xs) if xs else None,
        }

    return {
        "share_pooled": len(ours) / pooled if pooled else None,
        "baseline_abs_error_pct_there": stats(theirs),
        "monitor_abs_error_pct_there": stats(ours),
        "seconds_to_a_baseline_crossing_there": stats(near),
        "seconds_to_a_baseline_crossing_all_instants": stats(everywhere),
        "share_there_within_10_s_of_a_crossing": (
            sum(d <= 10.0 for d in near) / len(near) if near else None
        ),
        "share_of_all_instants_within_10_s_of_a_crossing": (
            sum(d <= 10.0 for d in everywhere) / len(everywhere) if everywhere else None
        ),
        "vehicles_where_baseline_better_on_average": [
            r.seed for r in runs if r.baseline_mean_abs_pct <= r.mean_abs_pct
        ],
    }


def truth_of(path: Path) -> float:
    with path.open("rb") as f:
        for _s, _c, msg in make_reader(f).iter_messages(topics=["/truth/summary"]):
            value = json.loads(msg.data).get("empty_time_s")
            if value is not None:
                return float(value)
    raise SystemExit(f"{path}: no /truth/summary with empty_time_s")


def fly(seed: int, fraction: float, out: Path) -> None:
    cmd = [
        sys.executable,
        "-m",
        "uav_energy",
        "sim",
        "--mission",
        "survey",
        "--speed",
        "0",
        "--packs",
        "2",
        "--perturb",
        str(fraction),
        "--seed",
        str(seed),
        "--record",
        str(out),
        "--quiet",
    ]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)


def evaluate(path: Path, seed: int, adapt: bool | None, rotor_source: str = "auto") -> VehicleRun:
    truth = truth_of(path)
    config = MonitorConfig(
        mission=load_mission("survey"), adapt=adapt, rotor_source=rotor_source, reserve_fraction=0.0
    )
    mon = EnergyMonitor(config)
    drawable = PHANTOM2_E300.battery.splitting_factor * PHANTOM2_E300.battery.capacity_as
    run = VehicleRun(seed, truth)
    fills: dict[int, float] = {}
    currents: deque[tuple[float, float]] = deque()
    src = ReplaySource(path, decoder=Decoder())
    try:
        for item in src:
            for s in item.samples:
                if isinstance(s, BatterySample) and s.battery_id >= 0:
                    if math.isfinite(s.remaining_fraction):
                        fills[s.battery_id] = s.remaining_fraction
                    if math.isfinite(s.current_a) and s.current_a > 0:
                        t = s.time_ns / 1e9
                        currents.append((t, s.current_a))
                        while currents and currents[0][0] < t - BASELINE_WINDOW_S:
                            currents.popleft()
                e = mon.update(s)
                if e is None:
                    continue
                p = e.prediction
                t = p.elapsed_s
                if t < FROM_FRACTION * truth or t >= truth or p.predicted_flight_end_s is None:
                    continue
                if not currents or not fills:
                    continue
                mean_i = sum(i for _, i in currents) / len(currents)
                base_end = t + sum(fills.values()) * drawable / mean_i
                run.fractions.append(t / truth)
                run.errors_pct.append(100 * (p.predicted_flight_end_s - truth) / truth)
                run.baseline_pct.append(100 * (base_end - truth) / truth)
                band = p.remaining_flight_time_band_s
                left = truth - t
                run.covered.append(band is not None and band.low <= left <= band.high)
                if band is not None and left > 0:
                    run.band_rel_width.append((band.high - band.low) / left)
                rem, margin = p.mission_remaining_time_s, p.mission_margin_s
                if rem is not None and margin is not None and margin < 1e8:
                    run.mission_end_pct.append(100 * (t + rem + margin - truth) / truth)
                    mb = p.mission_margin_band_s
                    run.mission_covered.append(
                        mb is not None and mb.low <= truth - t - rem <= mb.high
                    )
                    if mb is not None and truth > t:
                        run.mission_band_rel_width.append((mb.high - mb.low) / (truth - t))
    finally:
        src.close()
    return run


def report(runs: list[VehicleRun]) -> dict[str, object]:
    worst = [r.worst_pct for r in runs]
    covered = [c for r in runs for c in r.covered]
    widths = [w for r in runs for w in r.band_rel_width]
    return {
        "vehicles": len(runs),
        "worst_error_pct": {"median": statistics.median(worst), "max": max(worst)},
        "baseline_worst_error_pct": {
            "median": statistics.median(r.baseline_worst_pct for r in runs),
            "max": max(r.baseline_worst_pct for r in runs),
        },
        "within_2pct_vehicles": int(sum(w <= 2.0 for w in worst)),
        "mean_abs_error_pct": {
            "median": statistics.median(r.mean_abs_pct for r in runs),
            "max": max(r.mean_abs_pct for r in runs),
        },
        "baseline_mean_abs_error_pct": {
            "median": statistics.median(r.baseline_mean_abs_pct for r in runs),
            "max": max(r.baseline_mean_abs_pct for r in runs),
        },
        "vehicles_better_on_average": int(
            sum(r.mean_abs_pct < r.baseline_mean_abs_pct for r in runs)
        ),
        "not_worse_than_baseline_share": min(r.not_worse for r in runs),
        "baseline_better_at": baseline_wins(runs),
        "band_coverage": float(sum(covered) / len(covered)),
        "mission_end_worst_pct": _median_max(
            [max(map(abs, r.mission_end_pct)) for r in runs if r.mission_end_pct]
        ),
        "mission_end_band_coverage": _share([c for r in runs for c in r.mission_covered]),
        "mission_end_band_median_rel_width": _median(
            [w for r in runs for w in r.mission_band_rel_width]
        ),
        "mission_end_mean_abs_pct": _median_max(
            [statistics.fmean(map(abs, r.mission_end_pct)) for r in runs if r.mission_end_pct]
        ),
        "band_mean_rel_width": statistics.fmean(widths) if widths else None,
        "per_vehicle": [
            {
                "seed": r.seed,
                "truth_s": r.truth_s,
                "worst_pct": r.worst_pct,
                "mean_abs_pct": r.mean_abs_pct,
                "baseline_mean_abs_pct": r.baseline_mean_abs_pct,
                "baseline_worst_pct": r.baseline_worst_pct,
                "not_worse_share": r.not_worse,
                "coverage": float(sum(r.covered) / len(r.covered)),
            }
            for r in runs
        ],
    }


def _median_max(values: list[float]) -> dict[str, float] | None:
    return {"median": statistics.median(values), "max": max(values)} if values else None


def _median(values: list[float]) -> float | None:
    return statistics.median(values) if values else None


def _share(flags: list[bool]) -> float | None:
    return float(sum(flags) / len(flags)) if flags else None


def plot(runs: list[VehicleRun], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from uav_energy.outputs import save_figure

    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    for r in runs:
        a.plot(r.fractions, r.errors_pct, lw=0.8)
        b.plot(r.fractions, r.baseline_pct, lw=0.8)
    for ax, title in ((a, "monitor (adapting)"), (b, "current-only baseline")):
        ax.axhline(2, color="k", ls="--", lw=0.6)
        ax.axhline(-2, color="k", ls="--", lw=0.6)
        ax.set_ylabel("flight end error (%)")
        ax.set_title(title)
    b.set_xlabel("fraction of the true flight")
    fig.tight_layout()
    save_figure(fig, path)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicles", type=int, default=20)
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--perturb", type=float, default=0.15)
    ap.add_argument("--adapt", choices=["on", "off"], default="on")
    ap.add_argument(
        "--rotor-source",
        choices=["auto", "commands", "current"],
        default="auto",
        help="what drives the monitor's load (current: the measured current only)",
    )
    ap.add_argument("--plot", type=Path, default=None)
    ap.add_argument(
        "--logs",
        type=Path,
        default=None,
        help="keep the flown logs in this folder and reuse those already there (same seed)",
    )
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    runs = []
    with tempfile.TemporaryDirectory(prefix="bench-adapt-") as tmp:
        folder = args.logs or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        for k in range(args.vehicles):
            seed = args.first_seed + k
            log = folder / f"v{seed}-p{args.perturb:g}.mcap"
            if not log.exists():
                fly(seed, args.perturb, log)
            run = evaluate(log, seed, None if args.adapt == "on" else False, args.rotor_source)
            runs.append(run)
            print(
                f"vehicle {k + 1}/{args.vehicles} (seed {seed}): truth {run.truth_s:.1f} s, "
                f"worst {run.worst_pct:.2f}% (baseline {run.baseline_worst_pct:.2f}%), "
                f"band covers {100 * sum(run.covered) / len(run.covered):.0f}%",
                file=sys.stderr,
            )
            if args.logs is None:
                log.unlink()
    rep = report(runs)
    if args.plot:
        plot(runs, args.plot)
    if args.json:
        print(json.dumps(rep, indent=2))
    else:
        print(json.dumps({k: v for k, v in rep.items() if k != "per_vehicle"}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
