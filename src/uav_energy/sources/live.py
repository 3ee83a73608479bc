"""A live MAVLink link as a source of the same samples replay gives.

The monitor acts as a ground station: it heartbeats (MAV_TYPE_GCS, 1 Hz), downloads the
mission with the mission protocol once the vehicle is heard (and follows MISSION_ITEM_INT /
MISSION_CURRENT it sees pass), and asks for nothing else: telemetry arrives as the vehicle
streams it. Each frame's time is the vehicle's time (:mod:`uav_energy.sources.clock`), which
is also what an export with ``copy_input`` records as log_time, so a replay of that file
reproduces the run.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from uav_energy.mavlink.connection import Link
from uav_energy.mavlink.decode import Decoder
from uav_energy.mavlink.dialect import mavlink
from uav_energy.mavlink.mission_client import MissionClient
from uav_energy.samples import VEHICLE_PARAMS
from uav_energy.sources.clock import VehicleClock
from uav_energy.sources.replay import ReplayItem

GCS_SYSTEM_ID = 255
GCS_COMPONENT_ID = 190
MAV_TYPE_GCS = 6


@dataclass
class LiveStats:
    frames: int = 0
    vehicle_heartbeats: int = 0
    """HEARTBEATs from anything but a ground station: a vehicle is there."""
    last_frame_wall_s: float | None = None
    mission_downloads: int = 0
    mission_error: str | None = None
    reconnects: int = 0
    per_type: dict[str, int] = field(default_factory=dict)


class LiveSource:
    def __init__(
        self,
        url: str = "udpin:127.0.0.1:14550",
        *,
        decoder: Decoder | None = None,
        system_id: int | None = None,
        allow_remote: bool = False,
        signing_key: bytes | None = None,
        request_mission: bool = True,
        clock_ns: Callable[[], int] = time.time_ns,
    ) -> None:
        self.link = Link(
            url,
            source_system=GCS_SYSTEM_ID,
            source_component=GCS_COMPONENT_ID,
            allow_remote=allow_remote,
            signing_key=signing_key,
            background_receive=True,
        )
        self.decoder = decoder or Decoder()
        self.system_id = system_id
        self.request_mission = request_mission
        self.clock_ns = clock_ns
        self.stats = LiveStats()
        self.vehicle_component = 1
        self.client: MissionClient | None = None
        self._next_heartbeat = 0.0
        self.autopilot: int | None = None
        self.clock = VehicleClock()

    def _send(self, msg: Any) -> None:
        self.link.send(msg)

    def _heartbeat(self, now_s: float) -> None:
        if now_s >= self._next_heartbeat:
            self._next_heartbeat = now_s + 1.0
            self._send(
                mavlink.MAVLink_heartbeat_message(
                    MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, mavlink.MAV_STATE_ACTIVE, 3
                )
            )

    def poll(self) -> list[ReplayItem]:
        """Everything received since the last call, decoded; drives heartbeats and the
        mission download. Never blocks."""
        now_s = time.monotonic()
        self._heartbeat(now_s)
        out: list[ReplayItem] = []
        for rx in self.link.poll():
            msg = rx.msg
            wall_ns = self.clock_ns()
            self.clock.observe(msg, wall_ns)
            t_ns = self.clock.time_ns(wall_ns)
            kind = msg.get_type()
            self.stats.frames += 1
            self.stats.last_frame_wall_s = now_s
            self.stats.per_type[kind] = self.stats.per_type.get(kind, 0) + 1
            sysid = msg.get_srcSystem()
            if kind == "HEARTBEAT" and msg.type != MAV_TYPE_GCS:
                self.stats.vehicle_heartbeats += 1
            if kind == "HEARTBEAT" and msg.type != MAV_TYPE_GCS and self.system_id is None:
                self.system_id = sysid
                self.vehicle_component = msg.get_srcComponent()
                self.autopilot = int(msg.autopilot)
            if self.client is not None and sysid == self.system_id:
                self.client.handle(msg, now_s)
            out.append(ReplayItem(t_ns, rx.frame, msg, self.decoder.decode(msg, t_ns)))
        self._drive_mission(now_s)
        return out

    def _drive_mission(self, now_s: float) -> None:
        if not self.request_mission or self.system_id is None:
            return
        if self.client is None:
            self.client = MissionClient(
                self._send,
                target_system=self.system_id,
                target_component=self.vehicle_component,
                system_id=GCS_SYSTEM_ID,
                component_id=GCS_COMPONENT_ID,
            )
            self.client.start_download(now_s)
            self._request_params()
            return
        self.client.tick(now_s)
        # The items themselves reach the monitor as the MISSION_ITEM_INT frames pass through
        # the decoder (live and replayed alike); the client only makes the vehicle send them.
        if self.client.done and self.client.result is not None and not self.stats.mission_downloads:
            self.stats.mission_downloads += 1
        elif self.client.done and self.client.error:
            self.stats.mission_error = self.client.error

    def _request_params(self) -> None:
        """Ask the vehicle for what the monitor reads of its parameters: its pack capacity,
        its low-battery thresholds, its motor outputs and their range (a log holds its
        parameters; a live link must ask, so that both start the monitor from the same
        statement)."""
        assert self.system_id is not None
        for name in VEHICLE_PARAMS:
            self._send(
                mavlink.MAVLink_param_request_read_message(
                    self.system_id, self.vehicle_component, name.encode("ascii"), -1
                )
            )

    def seconds_since_last_frame(self) -> float | None:
        if self.stats.last_frame_wall_s is None:
            return None
        return time.monotonic() - self.stats.last_frame_wall_s

    def close(self) -> None:
        self.link.close()
