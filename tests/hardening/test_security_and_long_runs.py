"""Listeners stay on loopback unless told; log metadata never becomes a path; a long live
run keeps its memory flat (the hour-long version runs under -m slow: `make test-slow`)."""

from __future__ import annotations

import os
import socket
import threading
import time
from dataclasses import replace

import pytest

from uav_energy.commands.monitor_args import monitor_config
from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.mavlink.connection import Link, LinkError
from uav_energy.missions import load_mission
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.pipeline import run_live
from uav_energy.sim.flight import SimOptions
from uav_energy.sim.vehicle import SyntheticVehicle, VehicleConfig
from uav_energy.sinks.base import Callback
from uav_energy.sources.live import LiveSource


@pytest.mark.parametrize(
    "url", ["udpin:0.0.0.0:14550", "udpout:8.8.8.8:14550", "tcp:192.168.1.10:5760"]
)
def test_non_loopback_addresses_are_refused_unless_allowed(url):
    with pytest.raises(LinkError, match="allow-remote"):
        Link(url, source_system=255, source_component=190)


def test_log_metadata_naming_a_mission_is_only_ever_a_built_in_name():
    class Args:
        profile = None
        mission = None
        current_mode = "paper"
        reserve = 0.1
        safety_factor = 1.2
        safety_margin = 60.0
        sysid = None
        pole_pairs = 1
        external_force = None
        dlc_source = None
        dlc_power = None

    assert monitor_config(Args(), "../../../../etc/passwd").mission is None
    assert monitor_config(Args(), "survey").mission is not None


def _rss_mb() -> float:
    with open(f"/proc/{os.getpid()}/statm") as f:
        pages = int(f.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 1e6


def _long_live_run(wall_s: float, speed: float) -> tuple[float, float, int]:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    big = replace(PHANTOM2_E300, battery=replace(PHANTOM2_E300.battery, capacity_as=10 * 36000.0))
    source = LiveSource(f"udpin:127.0.0.1:{port}", request_mission=False)
    monitor = EnergyMonitor(MonitorConfig(vehicle=big, mission=load_mission("survey")))
    sim = SyntheticVehicle(
        big,
        load_mission("survey"),
        SimOptions(),
        VehicleConfig(
            connect=f"udpout:127.0.0.1:{port}", speed=speed, duration_s=wall_s * speed + 10
        ),
    )
    stop = threading.Event()
    t = threading.Thread(target=sim.run, kwargs={"stop": stop}, daemon=True)
    t.start()
    samples: list[float] = []
    start = time.monotonic()

    def measure(e) -> None:  # type: ignore[no-untyped-def]
        if not samples or time.monotonic() - start >= len(samples) * wall_s / 10:
            samples.append(_rss_mb())

    summary = run_live(source, monitor, duration_s=wall_s, sinks=[Callback(measure)])
    stop.set()
    t.join(10)
    source.close()
    sim.link.close()
    return samples[1], samples[-1], summary.predictions


def test_a_short_live_run_keeps_its_memory_flat():
    first, last, n = _long_live_run(wall_s=12.0, speed=20.0)
    assert n > 1000
    assert last - first < 15.0  # MB, after the warm-up sample


@pytest.mark.slow
def test_a_one_hour_live_run_at_1x_keeps_its_memory_flat():
    first, last, n = _long_live_run(wall_s=3600.0, speed=1.0)
    print(f"RSS after warm-up {first:.1f} MB, at the end {last:.1f} MB, {n} predictions")
    assert last - first < 20.0
