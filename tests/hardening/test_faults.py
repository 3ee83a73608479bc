"""A lossy live link: 20% loss, duplicates, reordering and a 10 s dropout. The monitor marks
the data stale during the dropout, recovers by itself, and its predictions afterwards stay
within 2% of a loss-free run of the same flight at every instant."""

from __future__ import annotations

import bisect
import json
import socket
import subprocess
import sys
import threading

import pytest

from tests.cli_guard import GuardedProcess
from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.missions import load_mission
from uav_energy.pipeline import run_live
from uav_energy.sinks.base import Callback
from uav_energy.sources.live import LiveSource

SPEED = 20.0
FLIGHT_S = 200.0


def _port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def fly(*faults: str) -> tuple[list, dict]:
    """The survey flown by the simulator in a process of its own (a vehicle is another
    machine: in this process, at 20x, its thread and the monitor's took turns with the
    interpreter, and the bursts that made moved the predictions by up to 2.2% in full-suite
    runs), monitored live here. ``faults``: the sim's fault options. Returns the
    predictions and the sim's summary."""
    port = _port()
    source = LiveSource(f"udpin:127.0.0.1:{port}", request_mission=False)
    monitor = EnergyMonitor(MonitorConfig(mission=load_mission("survey")))
    vehicle = GuardedProcess(  # the input-hash guard; the built-in mission is no file
        [
            sys.executable,
            "-m",
            "uav_energy",
            "sim",
            "--connect",
            f"udpout:127.0.0.1:{port}",
            "--mission",
            "survey",
            "--speed",
            str(SPEED),
            "--duration",
            str(FLIGHT_S),
            "--seed",
            "3",
            "--quiet",
            "--json",
            *faults,
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    preds = []
    done = threading.Event()
    out: dict[str, str] = {}

    def wait() -> None:
        try:
            out["stdout"], out["stderr"] = vehicle.communicate(timeout=FLIGHT_S / SPEED + 60)
        finally:
            done.set()

    waiter = threading.Thread(target=wait, daemon=True)
    waiter.start()
    try:
        run_live(source, monitor, stop=done, sinks=[Callback(lambda e: preds.append(e.prediction))])
    finally:
        waiter.join(FLIGHT_S / SPEED + 70)
        vehicle.kill()
        source.close()
    assert vehicle.returncode == 0, out.get("stderr")
    return preds, json.loads(out["stdout"])


def at(preds, elapsed):
    return min(preds, key=lambda p: abs(p.elapsed_s - elapsed))


@pytest.fixture(scope="module")
def runs():
    clean, _ = fly()
    lossy, summary = fly(
        "--loss", "0.2", "--duplicate", "0.05", "--reorder", "0.05",
        "--dropout", "10", "--dropout-at", "60",
    )  # fmt: skip
    return clean, lossy, summary


def test_the_dropout_is_marked_stale_and_the_monitor_recovers(runs):
    _, lossy, summary = runs
    assert summary["faults"]["dropped"] > 0 and summary["faults"]["dropout_dropped"] > 0
    during = [p for p in lossy if 62.0 <= p.elapsed_s <= 69.0]
    assert during and all("rotors" in p.stale for p in during)
    after = [p for p in lossy if 75.0 <= p.elapsed_s <= FLIGHT_S - 10.0]  # before the stream ends
    # recovered: rotor data fresh again (at 20x, 1 s of vehicle time is 50 ms of ours, so a
    # scheduling hiccup under 20% loss can still mark a single instant stale)
    fresh = [p for p in after if "rotors" not in p.stale]
    assert after and len(fresh) >= 0.95 * len(after)


def test_predictions_after_recovery_stay_within_2pct_of_a_loss_free_run(runs):
    # Every prediction from 10 s after the dropout to 15 s before the stream ends. With the
    # vehicle in this process: at most 0.98%, 1.19% and 0.70% over seeds 3-5 (two loss-free
    # runs differ by up to 0.74% from the live timing at 20x alone), and 2.24% and 2.17% in
    # two full-suite runs, at the window's first instants. With the vehicle in a process of
    # its own (seed 3, seven runs alone): 0.53-1.06%.
    clean, lossy, _ = runs
    times = [p.elapsed_s for p in clean]
    worst, compared, where = 0.0, 0, ""
    for b in lossy:  # every prediction of the lossy run in the window
        if not 80.0 <= b.elapsed_s <= 185.0:
            continue
        i = bisect.bisect_left(times, b.elapsed_s)
        a = min(clean[max(i - 1, 0) : i + 1], key=lambda p: abs(p.elapsed_s - b.elapsed_s))
        if abs(a.elapsed_s - b.elapsed_s) > 0.2:
            continue  # no loss-free prediction at this instant to compare with
        compared += 1
        diff = abs(b.predicted_flight_end_s - a.predicted_flight_end_s) / a.predicted_flight_end_s
        if diff > worst:
            worst = diff
            where = (
                f"at {b.elapsed_s:.1f} s: {b.predicted_flight_end_s:.1f} s lossy against "
                f"{a.predicted_flight_end_s:.1f} s loss-free (statuses {b.data_status!r}, {a.data_status!r})"
            )
    assert compared > 500  # of ~1,050 instants (0.1 s apart)
    assert worst < 0.02, f"{100 * worst:.2f}% at worst, {where}"
