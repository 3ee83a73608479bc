"""Live monitoring over UDP against the synthetic vehicle; live and replay agree."""

from __future__ import annotations

import dataclasses
import socket
import threading

import pytest

from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.missions import load_mission
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.pipeline import replay_log, run_live
from uav_energy.sim.flight import SimOptions
from uav_energy.sim.vehicle import SyntheticVehicle, VehicleConfig
from uav_energy.sinks.base import Callback
from uav_energy.sinks.export import PredictionExporter
from uav_energy.sources.live import LiveSource


def _port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _fly(
    port: int, speed: float, seconds: float, tmp_path, idle_predictions: bool = True, **vehicle_cfg
):
    source = LiveSource(f"udpin:127.0.0.1:{port}")
    config = MonitorConfig(mission=load_mission("paper"))
    monitor = EnergyMonitor(config)
    sim = SyntheticVehicle(
        PHANTOM2_E300,
        load_mission("paper"),
        SimOptions(),
        VehicleConfig(
            connect=f"udpout:127.0.0.1:{port}",
            speed=speed,
            duration_s=seconds * speed + 5,
            **vehicle_cfg,
        ),
    )
    stop = threading.Event()
    t = threading.Thread(target=sim.run, kwargs={"stop": stop}, daemon=True)
    preds = []
    out = tmp_path / "live.mcap"
    with PredictionExporter(out, source="test", copy_input=True) as ex:
        t.start()
        summary = run_live(
            source,
            monitor,
            exporter=ex,
            duration_s=seconds,
            idle_predictions=idle_predictions,
            sinks=[Callback(lambda e: preds.append(e.prediction))],
        )
    stop.set()
    t.join(10)
    source.close()
    sim.link.close()
    return summary, preds, out, config, sim


def test_live_monitor_downloads_the_mission_and_predicts_on_vehicle_time(tmp_path):
    summary, preds, _, _, sim = _fly(_port(), 10.0, 3.0, tmp_path)
    assert summary.mission_downloaded and summary.frames > 500
    last = preds[-1]
    assert last.data_status == "ok"
    # ~30 s of flight seen in 3 s of wall time: the monitor runs on the vehicle's clock
    assert 20.0 < last.elapsed_s < 40.0
    truth = sim.engine.sample()
    assert last.consumed_model_as == pytest.approx(truth.consumed_charge_as, rel=0.03)


def test_the_same_stream_gives_the_same_predictions_live_and_replayed(tmp_path):
    # predictions the stream caused (not the idle ticks a silent link gets)
    _, live, out, config, _ = _fly(_port(), 10.0, 2.0, tmp_path, idle_predictions=False)
    replayed = []
    replay_log(out, config, sinks=[Callback(lambda e: replayed.append(e.prediction))])
    assert len(live) > 100
    assert len(replayed) == len(live)
    for a, b in zip(live, replayed, strict=True):
        assert dataclasses.asdict(a) == dataclasses.asdict(b)
