"""The one place sources are made, from what a user asked for: the CLI and the dashboard
both open their live link and their replay through here."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from uav_energy.mavlink.decode import Decoder
from uav_energy.sources.replay import ReplaySource

if TYPE_CHECKING:
    from uav_energy.sources.live import LiveSource


@dataclass(frozen=True)
class LiveSpec:
    """A live MAVLink link as the monitor listens to it (like a ground station)."""

    connect: str = "udpin:127.0.0.1:14550"
    pole_pairs: int = 1
    system_id: int | None = None
    allow_remote: bool = False
    signing_key: bytes | None = None
    request_mission: bool = True


@dataclass(frozen=True)
class ReplaySpec:
    """A recorded log (the project's MCAP), a window of it and the pace."""

    path: Path
    pole_pairs: int = 1
    start_s: float | None = None
    end_s: float | None = None
    speed: float = 0.0


def open_live(spec: LiveSpec) -> LiveSource:
    # imported here: the live link brings pymavlink's mavutil, which imports every dialect
    # (~0.3 s), where a replay needs none of it
    from uav_energy.sources.live import LiveSource

    return LiveSource(
        spec.connect,
        decoder=Decoder(pole_pairs=spec.pole_pairs),
        system_id=spec.system_id,
        allow_remote=spec.allow_remote,
        signing_key=spec.signing_key,
        request_mission=spec.request_mission,
    )


def open_replay(
    spec: ReplaySpec,
    *,
    decoder: Decoder | None = None,
    stop: object = None,
    name: str | None = None,
) -> ReplaySource:
    """``decoder`` shared with another source of the same log (the warm-up before a window
    and the window decode with one), else a new one for ``spec.pole_pairs``."""
    return ReplaySource(
        spec.path,
        decoder=decoder or Decoder(pole_pairs=spec.pole_pairs),
        start_s=spec.start_s,
        end_s=spec.end_s,
        speed=spec.speed,
        stop=stop,
        name=name,
    )
