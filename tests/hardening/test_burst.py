"""A burst of 10,000 msg/s (3 s here, 30 s under -m slow): the monitor counts every frame
that was sent (nothing dropped) and keeps predicting."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import threading

import pytest

from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.pipeline import run_live
from uav_energy.sources.live import LiveSource

SENDER = textwrap.dedent(
    """
    import socket, sys, time
    from uav_energy.mavlink.dialect import mavlink
    port, rate, seconds = int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3])
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    def esc(k):
        rpm = [9000 + k % 50] * 4
        return mavlink.MAVLink_esc_telemetry_1_to_4_message([30]*4, [1150]*4, [2400]*4, [k % 1000]*4, rpm, [k % 65535]*4)
    def batt(k):
        return mavlink.MAVLink_battery_status_message(0, 0, 0, 32767, [3900]*3 + [65535]*7, 10000, k, 10, 80, 0, 0, [0]*4, 0, 0)
    def hb(k):
        return mavlink.MAVLink_heartbeat_message(2, 3, 0, 3, 4, 3)
    makers = [esc] * 8 + [batt, hb]
    frames = [makers[k % 10](k).pack(mav) for k in range(2000)]
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    n, total = 0, int(rate * seconds)
    t0 = time.perf_counter()
    while n < total:
        for _ in range(100):
            tx.sendto(frames[n % len(frames)], ("127.0.0.1", port))
            n += 1
        ahead = n / rate - (time.perf_counter() - t0)
        if ahead > 0:
            time.sleep(ahead)
    print(n, time.perf_counter() - t0)
    """
)


def burst(seconds: float, rate: float = 10_000.0):
    src = LiveSource("udpin:127.0.0.1:0", request_mission=False)
    port = src.link.conn.port.getsockname()[1]
    mon = EnergyMonitor(MonitorConfig())
    stop = threading.Event()
    proc = subprocess.Popen(
        [sys.executable, "-c", SENDER, str(port), str(rate), str(seconds)],
        stdout=subprocess.PIPE,
        text=True,
    )
    summary_box = {}

    def drain() -> None:
        summary_box["s"] = run_live(src, mon, stop=stop)

    t = threading.Thread(target=drain)
    t.start()
    out, _ = proc.communicate(timeout=seconds * 5 + 30)
    sent, wall = out.split()
    # let the monitor drain what is still queued (up to 60 s: the receiver's queue holds a
    # backlog a slow machine builds up over a long burst), then stop
    for _ in range(1200):
        if src.stats.frames + src.link.stats.bad_data >= int(sent):
            break
        threading.Event().wait(0.05)
    stop.set()
    t.join(30)
    src.close()
    return int(sent), float(wall), summary_box["s"], mon


def test_a_10k_msg_per_s_burst_loses_nothing():
    sent, wall, summary, mon = burst(3.0)
    assert wall < 3.6  # the sender kept its rate
    assert summary.frames == sent
    assert summary.predictions >= 25 and mon.latest is not None


@pytest.mark.slow
def test_a_30_s_10k_msg_per_s_burst_loses_nothing():
    sent, _, summary, _ = burst(30.0)
    assert summary.frames == sent
