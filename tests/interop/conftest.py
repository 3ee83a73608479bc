"""Fixtures for interop tests: our synthetic vehicle in a thread, on a free loopback port."""

from __future__ import annotations

import socket
import threading
from collections.abc import Iterator
from contextlib import contextmanager

from uav_energy.missions import load_mission
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.sim.flight import SimOptions
from uav_energy.sim.vehicle import SimSummary, SyntheticVehicle, VehicleConfig


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class RunningSim:
    def __init__(self, sim: SyntheticVehicle) -> None:
        self.sim = sim
        self.stop = threading.Event()
        self.summary: SimSummary | None = None
        self.error: BaseException | None = None
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        try:
            self.summary = self.sim.run(stop=self.stop)
        except BaseException as err:  # surfaced by the fixture
            self.error = err


@contextmanager
def running_sim(
    connect: str, mission: str = "paper", speed: float = 1.0, **config
) -> Iterator[RunningSim]:
    sim = SyntheticVehicle(
        PHANTOM2_E300,
        load_mission(mission),
        SimOptions(),
        VehicleConfig(connect=connect, speed=speed, duration_s=3600.0, **config),
    )
    run = RunningSim(sim)
    run.thread.start()
    try:
        yield run
    finally:
        run.stop.set()
        run.thread.join(10)
        sim.link.close()
        if run.error is not None:
            raise run.error
