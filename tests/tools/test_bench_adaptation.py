"""Issue 17's acceptance, on two of the benchmark's seeded vehicles (the benchmark runs 20):
a vehicle drawn within +-15% of the profile, replayed with the unperturbed profile, is
predicted within 2% from 30% of its flight on, and the 90% band holds the truth at about
its stated rate; with --adapt off the same vehicles are not."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _bench():
    spec = importlib.util.spec_from_file_location(
        "bench_adaptation", ROOT / "tools" / "bench_adaptation.py"
    )
    mod = importlib.util.module_from_spec(spec)
    sys.modules["bench_adaptation"] = mod  # its dataclasses look their module up
    assert spec.loader is not None
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    bench = _bench()
    tmp = tmp_path_factory.mktemp("vehicles")
    logs = {}
    for seed in (2, 5):  # the two whose packs the draw moved most (baseline 15% and 21% off)
        log = tmp / f"v{seed}.mcap"
        bench.fly(seed, 0.15, log)
        logs[seed] = log
    return bench, logs


def test_a_perturbed_vehicle_is_predicted_within_2pct_and_the_band_holds(flown):
    bench, logs = flown
    runs = [bench.evaluate(log, seed, None) for seed, log in logs.items()]
    for r in runs:
        assert len(r.errors_pct) > 1000
        assert r.worst_pct < 2.0, (r.seed, r.worst_pct)
        assert r.mean_abs_pct < r.baseline_mean_abs_pct
    covered = [c for r in runs for c in r.covered]
    assert 0.80 <= sum(covered) / len(covered) <= 0.99


def test_trusting_the_profile_misses_the_same_vehicles(flown):
    bench, logs = flown
    worst = [bench.evaluate(log, seed, False).worst_pct for seed, log in logs.items()]
    assert max(worst) > 4.0
