"""Shared pieces of the mission protocol tests: missions, and rigs of state machines on a bus."""

from __future__ import annotations

import struct

from tests.mavlink.memory_link import Bus
from uav_energy.errors import UavEnergyError
from uav_energy.mavlink.dialect import mavlink
from uav_energy.mavlink.mission_client import MissionClient
from uav_energy.mavlink.mission_protocol import MAX_RETRIES
from uav_energy.mavlink.mission_server import MissionServer
from uav_energy.missions.items import (
    MAV_CMD_NAV_LAND,
    MAV_CMD_NAV_TAKEOFF,
    MAV_CMD_NAV_WAYPOINT,
    MissionItem,
)

GCS = (255, 190)
VEHICLE = (1, 1)


def mission(n: int, *, lat_e7: int = 473977419, lon_e7: int = 85455938) -> list[MissionItem]:
    """``n`` items as a vehicle would serve them (item 0 current); floats exact in float32."""
    items = []
    for seq in range(n):
        command = MAV_CMD_NAV_WAYPOINT
        if seq == 0:
            command = MAV_CMD_NAV_TAKEOFF
        elif seq == n - 1:
            command = MAV_CMD_NAV_LAND
        items.append(
            MissionItem(
                seq=seq,
                command=command,
                param1=float(seq % 4),
                x=lat_e7 + 1000 * seq,
                y=lon_e7 - 700 * seq,
                z=20.0 + 0.5 * (seq % 9),
                current=int(seq == 0),
            )
        )
    return items


OLD = mission(4, lat_e7=-337000000, lon_e7=1511000000)


class Rig:
    """A bus with one vehicle (MissionServer) and one ground station (MissionClient)."""

    def __init__(
        self,
        old: list[MissionItem] | None = None,
        *,
        max_retries: int = MAX_RETRIES,
        refuse: UavEnergyError | None = None,
        seed: int = 0,
        loss: float = 0.0,
        duplicate: float = 0.0,
        reorder: float = 0.0,
    ) -> None:
        self.bus = Bus(seed=seed, loss=loss, duplicate=duplicate, reorder=reorder)
        self.vehicle = self.bus.attach(*VEHICLE)
        self.gcs = self.bus.attach(*GCS)
        self.replaced: list[tuple[float, list[MissionItem]]] = []
        self.set_current: list[int] = []

        def on_replaced(items: list[MissionItem]) -> None:
            if refuse is not None:
                raise refuse
            self.replaced.append((self.bus.now_s, items))

        self.server = MissionServer(
            self.vehicle.send,
            list(OLD if old is None else old),
            on_replaced=on_replaced,
            on_set_current=self.set_current.append,
            max_retries=max_retries,
        )
        self.vehicle.machine = self.server
        self.client = MissionClient(self.gcs.send, target_system=1, max_retries=max_retries)
        self.gcs.machine = self.client

    def download(self, **kwargs: int) -> float:
        self.client.start_download(self.bus.now_s, **kwargs)
        return self.bus.run(lambda: self.client.done, max_s=900)

    def upload(self, items: list[MissionItem], **kwargs: int) -> float:
        self.client.start_upload(items, self.bus.now_s, **kwargs)
        return self.bus.run(lambda: self.client.done, max_s=900)


def seqs(messages: list) -> list[int]:
    return [m.seq for m in messages]


def float32(value: float) -> float:
    return struct.unpack("<f", struct.pack("<f", value))[0]


def wire(msg, sender: tuple[int, int] = GCS):
    """``msg`` packed by ``sender`` and parsed back, as a receiver sees it."""
    out = mavlink.MAVLink(None, srcSystem=sender[0], srcComponent=sender[1])
    (parsed,) = mavlink.MAVLink(None).parse_buffer(msg.pack(out))
    return parsed


class TwoGroundStations:
    """One vehicle and two ground stations (255 and 254) on one bus."""

    def __init__(self, old: list[MissionItem] = OLD) -> None:
        self.bus = Bus()
        self.vehicle = self.bus.attach(*VEHICLE)
        self.server = MissionServer(self.vehicle.send, old)
        self.vehicle.machine = self.server
        self.clients = []
        for system_id in (255, 254):
            gcs = self.bus.attach(system_id, 190)
            gcs.machine = MissionClient(gcs.send, target_system=1, system_id=system_id)
            self.clients.append(gcs.machine)
