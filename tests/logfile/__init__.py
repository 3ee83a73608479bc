"""Helpers shared by the log-format tests: real MAVLink frames and a fake clock."""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from uav_energy.logfile import LogWriter
from uav_energy.mavlink.dialect import MAVLink_esc_status_message, mavlink

T0_NS = 1_767_225_600_000_000_000  # 2026-01-01T00:00:00Z, Unix-epoch ns
NAN = math.nan
INF = math.inf


def sample_messages() -> list[Any]:
    """One of each message type the project cares about, with and without unknown values."""
    return [
        mavlink.MAVLink_heartbeat_message(2, 3, 81, 4, 4, 3),
        mavlink.MAVLink_battery_status_message(
            0, 1, 3, 2512, [4012, 4005, 3998, 4001] + [65535] * 6, 1234, 567, 8901, 73, 900, 1
        ),
        # BATTERY_STATUS has no float field; "unknown" is its -1 / INT16_MAX / UINT16_MAX sentinels
        mavlink.MAVLink_battery_status_message(1, 0, 0, 32767, [65535] * 10, -1, -1, -1, -1),
        mavlink.MAVLink_esc_telemetry_1_to_4_message(
            [40, 41, 42, 43],
            [1610, 1605, 1600, 1598],
            [1250, 1300, 1275, 1260],
            [100, 110, 105, 108],
            [5400, 5450, 5380, 5420],
            [1, 2, 3, 4],
        ),
        mavlink.MAVLink_global_position_int_message(
            123456, 453_000_000, -755_000_000, 120_000, 30_000, -150, 25, -3, 9000
        ),
        mavlink.MAVLink_statustext_message(6, b"Battery 1 is low: 3.52 V/cell", 0, 0),
        MAVLink_esc_status_message(
            0,
            1_234_567_890,
            [5400, 5450, 5380, 5420],
            [15.9, 15.8, 15.9, 15.85],
            [12.5, 13.0, 12.75, 12.6],
        ),
        # NaN is MAVLink's "unknown"; infinities are not JSON either
        MAVLink_esc_status_message(
            0, 1_234_567_900, [5400, 0, 5380, 0], [15.9, NAN, 15.9, NAN], [NAN, 13.0, INF, -INF]
        ),
        mavlink.MAVLink_vfr_hud_message(12.5, 12.1, 270, 55, 30.25, NAN),
    ]


class Link:
    """A sender (system 1, component 1) and an independent receiving parser."""

    def __init__(self, sysid: int = 1, compid: int = 1) -> None:
        self.sender = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.parser = mavlink.MAVLink(None)

    def frame(self, msg: Any, *, force_mavlink1: bool = False) -> tuple[bytes, Any]:
        """(wire frame, the message the parser decodes from it)."""
        frame = msg.pack(self.sender, force_mavlink1=force_mavlink1)
        self.sender.seq = (self.sender.seq + 1) % 256
        decoded = self.parser.parse_char(frame)
        assert decoded is not None, msg
        return frame, decoded

    def frames(self, msgs: Iterable[Any]) -> list[tuple[bytes, Any]]:
        return [self.frame(m) for m in msgs]


class FakeClock:
    """A clock in Unix-epoch ns that advances only when told."""

    def __init__(self, start_ns: int = T0_NS) -> None:
        self.now_ns = start_ns

    def __call__(self) -> int:
        return self.now_ns

    def advance(self, seconds: float) -> None:
        self.now_ns += round(seconds * 1e9)


def write_log(
    path: Path, n_frames: int, *, step_ns: int = 10_000_000, finish: bool = True, **writer_args: Any
) -> list[tuple[int, bytes]]:
    """A log of ``n_frames`` GLOBAL_POSITION_INT frames (raw + JSON): their (log time, frame)."""
    link = Link()
    written = []
    writer = LogWriter(path, source="test", **writer_args)
    for i in range(n_frames):
        msg = mavlink.MAVLink_global_position_int_message(
            i, i, -i, 100 + i, i % 500, 1, -1, 0, i % 36000
        )
        frame, decoded = link.frame(msg)
        t = T0_NS + i * step_ns
        writer.write_mavlink(frame, decoded, t)
        written.append((t, frame))
    if finish:
        writer.finish()
    return written
