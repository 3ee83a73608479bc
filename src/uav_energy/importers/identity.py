"""Who flew: the vehicle's identity as each log format states it, for the import's
:meth:`~uav_energy.importers.report.ReportBuilder.identify` (written into the imported log's
metadata as ``vehicle_<key>``; read back by :mod:`uav_energy.log_identity`).

- PX4 ULog: the info fields ``sys_uuid`` (the autopilot's unique id), ``ver_hw`` (+
  ``ver_hw_subtype``: the board), ``sys_name``, ``ver_sw_release`` and ``ver_sw`` (the
  firmware, its version and git hash).
- ArduPilot DataFlash: the banner ArduPilot writes as MSG at boot, ``ArduCopter V3.6.7
  (38b8af17)`` (the firmware) and ``fmuv3 002F001F 33375111 37353832`` (the board and its
  96-bit unique id); newer logs' VER record (``FWS`` firmware string, ``BU`` build), and
  the parameter BRD_SERIAL_NUM, which comes through the log's PARAM_VALUEs.
- Betaflight blackbox: the header's ``Firmware revision``, ``Board information`` and
  ``Craft name``.

The system id and what describes the airframe (cells, pole pairs, motors) are parameters,
which the import already sends as PARAM_VALUE; the replay reads them there.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

from uav_energy.importers.report import ReportBuilder

_PX4_RELEASE_TYPES = {0: " dev", 64: " alpha", 128: " beta", 192: " rc", 255: ""}
"""The last byte of PX4's ``ver_sw_release`` (FIRMWARE_VERSION_TYPE)."""

_ARDUPILOT_BANNER = re.compile(
    r"^(Ardu\w+|APM:\w+|Rover|Blimp|AntennaTracker)\s+V?\d+\.\d+(\.\d+)?\b.*$"
)
"""The firmware line ArduPilot writes at boot: ``ArduCopter V3.6.7 (38b8af17)``."""
_ARDUPILOT_BOARD_UID = re.compile(
    r"^(\S+)\s+([0-9A-Fa-f]{8})\s+([0-9A-Fa-f]{8})\s+([0-9A-Fa-f]{8})$"
)
"""The board line: ``fmuv3 002F001F 33375111 37353832`` (name, 3 words of the MCU's UID)."""


def px4_release(value: object) -> str | None:
    """``ver_sw_release`` (0xMMmmpptt) as ``1.9.0 beta``; None when it is no version."""
    if not isinstance(value, int) or value <= 0:
        return None
    major, minor, patch, kind = (
        (value >> 24) & 0xFF,
        (value >> 16) & 0xFF,
        (value >> 8) & 0xFF,
        value & 0xFF,
    )
    return f"{major}.{minor}.{patch}{_PX4_RELEASE_TYPES.get(kind, f' type {kind}')}"


def from_ulog_info(info: Mapping[str, Any], report: ReportBuilder) -> None:
    """A ULog's info fields (``msg_info_dict``)."""
    uuid = info.get("sys_uuid")
    if isinstance(uuid, str) and uuid.strip("0 "):
        report.identify("autopilot_uid", uuid.strip())
    hw = info.get("ver_hw")
    if isinstance(hw, str) and hw.strip():
        sub = info.get("ver_hw_subtype")
        report.identify("board", hw + (f" {sub}" if isinstance(sub, str) and sub.strip() else ""))
    release = px4_release(info.get("ver_sw_release"))
    git = info.get("ver_sw")
    name = info.get("sys_name") if isinstance(info.get("sys_name"), str) else "PX4"
    parts = [name, f"v{release}" if release else None]
    if isinstance(git, str) and git.strip():
        parts.append(f"({git.strip()[:8]})")
    if release or (isinstance(git, str) and git.strip()):
        report.identify("firmware", " ".join(p for p in parts if p))


def from_dataflash_text(text: str, report: ReportBuilder) -> None:
    """One of a DataFlash log's MSG texts: the boot banner's firmware and board lines."""
    line = text.strip()
    if _ARDUPILOT_BANNER.match(line):
        report.identify("firmware", line)
        return
    m = _ARDUPILOT_BOARD_UID.match(line)
    if m is not None and not line.startswith(("u-blox", "GPS")):
        report.identify("board", m.group(1))
        report.identify("autopilot_uid", "".join(g.upper() for g in m.groups()[1:]))


def from_dataflash_version(fields: Mapping[str, Any], report: ReportBuilder) -> None:
    """A DataFlash VER record (ArduPilot 4.1 on): ``FWS`` the firmware string."""
    fws = fields.get("FWS")
    if isinstance(fws, bytes):
        fws = fws.rstrip(b"\x00").decode("utf-8", "replace")
    if isinstance(fws, str) and fws.strip():
        report.identify("firmware", fws)


def from_blackbox_headers(headers: Mapping[str, Any], report: ReportBuilder) -> None:
    """A Betaflight blackbox header."""
    for key, header in (
        ("firmware", "Firmware revision"),
        ("board", "Board information"),
        ("name", "Craft name"),
    ):
        value = headers.get(header)
        if isinstance(value, str) and value.strip():
            report.identify(key, value)
