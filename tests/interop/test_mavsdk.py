"""MAVSDK-Python (an independent MAVLink implementation, C++ core) against our vehicle:
discovery, mission download item for item, upload, battery and position telemetry."""

from __future__ import annotations

import asyncio
import math

import pytest

mavsdk_asyncio = pytest.importorskip("mavsdk.asyncio")
import mavsdk  # noqa: E402

mavsdk.log_subscribe(lambda *_a: True)  # keep MAVSDK's C++ log off stdout
from mavsdk.asyncio.plugins.mission_raw import MissionItem as MavsdkItem  # noqa: E402
from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync  # noqa: E402
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync  # noqa: E402

from tests.interop.conftest import free_udp_port, running_sim  # noqa: E402

pytestmark = pytest.mark.interop


async def _first(agen, timeout, pred=lambda v: True):
    async def get():
        async for v in agen:
            if pred(v):
                return v
        return None

    try:
        return await asyncio.wait_for(get(), timeout)
    finally:
        await agen.aclose()


async def _session(port, body):
    cfg = mavsdk_asyncio.Configuration.create_with_component_type(
        mavsdk_asyncio.ComponentType.GROUND_STATION
    )
    async with mavsdk_asyncio.Mavsdk(cfg) as mavsdk:
        await mavsdk.add_any_connection(f"udpin://127.0.0.1:{port}")
        return await body(mavsdk)


def test_mavsdk_discovers_downloads_and_reads_telemetry():
    port = free_udp_port()
    result = {}

    async def body(mavsdk):
        with running_sim(f"udpout:127.0.0.1:{port}") as run:
            system = await mavsdk.first_autopilot(timeout_s=10.0)
            assert system is not None, "MAVSDK did not discover the vehicle"
            result["autopilot"] = await system.autopilot_type()
            raw = MissionRawAsync(system)
            tel = TelemetryAsync(system)
            result["items"] = await asyncio.wait_for(raw.download_mission(), 15)
            result["battery"] = await _first(
                tel.subscribe_battery(), 10, lambda b: not math.isnan(b.voltage_v)
            )
            result["position"] = await _first(
                tel.subscribe_position(), 10, lambda p: not math.isnan(p.latitude_deg)
            )
            result["truth"] = run.sim.last_sample
            result["expected"] = run.sim.engine.mission.to_items()
            result["origin"] = run.sim.engine.mission.origin
            raw.destroy()
            tel.destroy()

    asyncio.run(_session(port, body))
    items, expected = result["items"], result["expected"]
    assert len(items) == len(expected)
    for got, want in zip(items, expected, strict=True):
        assert (got.seq, got.command, got.frame) == (want.seq, want.command, want.frame)
        assert (got.x, got.y) == (want.x, want.y)
        assert got.z == pytest.approx(want.z, abs=1e-4)
        assert got.param1 == pytest.approx(want.param1, abs=1e-6)
    truth = result["truth"]
    pack = truth.packs[truth.active_pack]
    assert result["battery"].voltage_v == pytest.approx(pack.voltage_v, abs=0.05)
    lat, lon, _ = result["origin"].to_global(*truth.position_m)
    assert result["position"].latitude_deg == pytest.approx(
        lat, abs=3e-4
    )  # ~30 m: it flies meanwhile
    assert result["position"].longitude_deg == pytest.approx(lon, abs=4e-4)


def test_mavsdk_upload_replaces_the_flown_mission():
    port = free_udp_port()
    out = {}

    async def body(mavsdk):
        with running_sim(f"udpout:127.0.0.1:{port}") as run:
            system = await mavsdk.first_autopilot(timeout_s=10.0)
            raw = MissionRawAsync(system)
            home = run.sim.engine.mission.to_items()[0]
            wp = run.sim.engine.mission.to_items()[1]
            items = [
                MavsdkItem(
                    0, home.frame, home.command, 1, 1, 0.0, 0.0, 0.0, 0.0, home.x, home.y, home.z, 0
                ),
                MavsdkItem(
                    1, wp.frame, 16, 0, 1, 3.0, 0.0, 0.0, float("nan"), wp.x + 2000, wp.y, 60.0, 0
                ),
                MavsdkItem(
                    2, wp.frame, 16, 0, 1, 0.0, 0.0, 0.0, float("nan"), wp.x, wp.y + 2000, 70.0, 0
                ),
            ]
            await asyncio.wait_for(raw.upload_mission(items), 15)
            await asyncio.sleep(0.3)
            out["uploads"] = run.sim.mission_uploads
            out["waypoints"] = run.sim.engine._pending or run.sim.engine.mission
            back = await asyncio.wait_for(raw.download_mission(), 15)
            out["back"] = back
            raw.destroy()

    asyncio.run(_session(port, body))
    assert out["uploads"] == 1
    assert len(out["waypoints"].waypoints) == 2
    assert [i.z for i in out["back"]][1:] == pytest.approx([60.0, 70.0])
