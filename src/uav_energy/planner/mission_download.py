"""``plan --connect URL``: the mission a live vehicle holds, downloaded with the MAVLink
mission protocol (MISSION_REQUEST_LIST, MISSION_COUNT, MISSION_REQUEST_INT per item,
MISSION_ITEM_INT, MISSION_ACK) as the live monitor downloads it: its
:class:`~uav_energy.sources.live.LiveSource` (a ground station's heartbeat, the download
started once the vehicle is heard, :class:`~uav_energy.mavlink.mission_client.MissionClient`'s
timeouts and retries).

The items are read as a log's are (:func:`~.mission_source.mission_from_record`): home is
a HOME_POSITION the vehicle sent while we listened, else item 0 (ArduPilot's home slot,
as the live monitor takes it). Nothing heard, a failed download, an empty mission: one
line each.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from uav_energy.errors import InputError
from uav_energy.missions.mission import Mission
from uav_energy.planner.mission_source import NO_MISSION_HINT, MissionRecord, mission_from_record
from uav_energy.samples import HomeSample

DEFAULT_TIMEOUT_S = 10.0
HOME_GRACE_S = 0.5
"""After the download, listen this long more for a HOME_POSITION (a vehicle streams it)."""


def mission_from_vehicle(
    url: str,
    *,
    timeout_s: float = DEFAULT_TIMEOUT_S,
    system_id: int | None = None,
    allow_remote: bool = False,
    clock: Callable[[], float] = time.monotonic,
    sleep: Callable[[float], None] = time.sleep,
) -> tuple[Mission, tuple[str, ...]]:
    """Listen on ``url`` for a vehicle, download its mission, and read it (see the module)."""
    from uav_energy.sources.live import LiveSource

    source = LiveSource(url, system_id=system_id, allow_remote=allow_remote)
    homes: dict[int, HomeSample] = {}
    try:
        t0 = clock()
        done_at: float | None = None
        while True:
            for item in source.poll():
                for s in item.samples:
                    if isinstance(s, HomeSample):
                        homes[s.system_id] = s
            client = source.client
            now = clock()
            if client is not None and client.done and done_at is None:
                done_at = now
            if done_at is not None and (
                client is not None
                and (client.error or source.system_id in homes or now - done_at >= HOME_GRACE_S)
            ):
                break
            if done_at is None and now - t0 > timeout_s:
                if source.system_id is None:
                    raise InputError(
                        f"--connect {url}: no vehicle heard in {timeout_s:g} s (no HEARTBEAT)",
                        hint="is the vehicle (or `uav-energy sim --connect`) sending to this "
                        "address?",
                    )
                raise InputError(
                    f"--connect {url}: the mission download from system {source.system_id} did "
                    f"not finish in {timeout_s:g} s",
                    hint="give --connect-timeout more seconds, or the mission as a file",
                )
            sleep(0.01)
        assert client is not None
        if client.error:
            raise InputError(
                f"--connect {url}: the mission download from system {source.system_id} "
                f"failed: {client.error}",
                hint="try again, or give the mission as a file",
            )
        items = tuple(client.result or ())
        vehicle = source.system_id
    finally:
        source.close()
    src = f"vehicle {vehicle} at {url}"
    if not items:
        raise InputError(
            f"{src}: the vehicle holds no mission (MISSION_COUNT 0)",
            hint="upload a mission to it first, or " + NO_MISSION_HINT,
        )
    rec = MissionRecord(
        items, len(items), homes.get(vehicle) if vehicle is not None else None, None
    )
    mission, notes = mission_from_record(src, rec, "the vehicle", name=f"vehicle-{vehicle}")
    return mission, (f"mission downloaded from system {vehicle} over {url}", *notes)
