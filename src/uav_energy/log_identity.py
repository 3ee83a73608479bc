"""Which vehicle flew, and when: the replay summary's ``vehicle`` and ``start_time_utc``.

The identity comes from what the log itself states, in this order:

- the imported log's metadata (``vehicle_*``: :mod:`uav_energy.importers.identity` reads
  ULog info fields, the DataFlash boot banner and VER record, a blackbox header);
- the log's AUTOPILOT_VERSION (a tlog's, a live recording's): ``uid2`` / ``uid``, the vendor
  and product ids, ``flight_sw_version``;
- the vehicle's parameters in the stream (SYSID_THISMAV / MAV_SYS_ID, BRD_SERIAL_NUM, cell
  count, motor poles, frame class), seen by :class:`~uav_energy.sinks.phase_tally.PhaseTally`.

``cell_count``, ``pole_pairs`` and ``motor_count`` carry their origin: a log parameter, the
vehicle's HEARTBEAT type, the ESC channels seen, the measured voltage, the profile, or the
replay's setting. The start time is the log's first message on the log's own clock (GPS
time, a ULog's GPS-UTC offset, DataFlash GPS week + ms, a blackbox header's date, a tlog's
or a recording's Unix times); null with the reason when the import fell back to the time
since boot.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from uav_energy.estimator.phases import FlightTally
from uav_energy.importers.report import IDENTITY_KEYS, IDENTITY_METADATA_PREFIX, REPORT_TOPIC

SYSTEM_ID_PARAMS = ("SYSID_THISMAV", "MAV_SYS_ID")
SERIAL_PARAMS = ("BRD_SERIAL_NUM",)
CELL_PARAMS = ("BAT1_N_CELLS", "BAT_N_CELLS", "VBAT_CELL_COUNT")
POLE_PARAMS = ("MOT_POLE_COUNT", "SERVO_BLH_POLES", "SERVO_FTW_POLES")
MOTOR_PARAMS = ("CA_ROTOR_COUNT", "FRAME_CLASS")
IDENTITY_PARAMS = frozenset(
    SYSTEM_ID_PARAMS + SERIAL_PARAMS + CELL_PARAMS + POLE_PARAMS + MOTOR_PARAMS
)
"""The parameters the replay keeps to describe the vehicle."""

FRAME_CLASS_MOTORS = {1: 4, 2: 6, 3: 8, 4: 8, 5: 6, 7: 3, 12: 12, 14: 10}
"""ArduPilot FRAME_CLASS -> motors (quad, hexa, octa, octaquad, Y6, tri, dodecahexa, deca)."""
MAV_TYPE_MOTORS = {2: 4, 13: 6, 14: 8, 15: 3, 29: 12, 35: 10}
"""MAV_TYPE -> motors (quadrotor, hexarotor, octorotor, tricopter, dodecarotor, decarotor)."""
MAV_TYPE_NAMES = {2: "QUADROTOR", 13: "HEXAROTOR", 14: "OCTOROTOR", 15: "TRICOPTER"}
MAX_CELL_V = 4.35
"""The highest voltage of a charged LiPo / LiHV cell: cells >= the highest pack voltage / this."""
AUTOPILOT_VERSION_TOPIC = "/mavlink/AUTOPILOT_VERSION"

_WHY = {
    "system_id": "the log has no vehicle message with a system id",
    "autopilot_uid": (
        "the log names no autopilot unique id (ULog sys_uuid, the DataFlash boot banner's "
        "board line, AUTOPILOT_VERSION uid/uid2)"
    ),
    "board": (
        "the log names no board (ULog ver_hw, the DataFlash boot banner, a blackbox header's "
        "Board information, AUTOPILOT_VERSION vendor/product ids)"
    ),
    "serial": (
        "the log names no serial number (ArduPilot BRD_SERIAL_NUM unset or 0; PX4 and "
        "Betaflight logs carry none)"
    ),
    "firmware": (
        "the log names no firmware (ULog ver_sw, the DataFlash boot banner or VER, a "
        "blackbox header's Firmware revision, AUTOPILOT_VERSION flight_sw_version)"
    ),
    "name": "the log names no craft (a Betaflight header's Craft name, empty or absent)",
}


def vehicle_identity(
    metadata: Mapping[str, str],
    autopilot_version: Mapping[str, Any] | None,
    tally: FlightTally,
    *,
    profile_cells: int,
    profile_voltage_v: float,
    pole_pairs_setting: int,
) -> tuple[dict[str, Any], dict[str, str]]:
    """(the ``vehicle`` dict, why each of its figures that is None is not there)."""
    said = {k: metadata.get(IDENTITY_METADATA_PREFIX + k) for k in IDENTITY_KEYS}
    if autopilot_version is not None:
        for key, value in _from_autopilot_version(autopilot_version).items():
            said[key] = said[key] or value
    params = tally.params
    system_id = next((int(params[p]) for p in SYSTEM_ID_PARAMS if p in params), None)
    serial = params.get("BRD_SERIAL_NUM")
    if serial is not None and serial > 0 and not said["serial"]:
        said["serial"] = str(int(serial))
    vehicle: dict[str, Any] = {
        "system_id": system_id if system_id is not None else tally.system_id,
        **said,
        "cell_count": _cells(params, tally, profile_cells, profile_voltage_v),
        "pole_pairs": _pole_pairs(params, pole_pairs_setting),
        "motor_count": _motors(params, tally),
    }
    reasons = {f"vehicle.{k}": _WHY[k] for k in _WHY if vehicle.get(k) is None}
    return vehicle, reasons


def _figure(value: int, origin: str) -> dict[str, Any]:
    return {"value": value, "origin": origin}


def _cells(
    params: Mapping[str, float], tally: FlightTally, profile_cells: int, profile_v: float
) -> dict[str, Any]:
    for name in CELL_PARAMS:
        v = params.get(name)
        if v is not None and v >= 1:
            return _figure(int(v), f"parameter {name}")
    top = tally.max_voltage_v
    if top is not None and top > 1.0:
        n = math.ceil(top / MAX_CELL_V)
        return _figure(
            n, f"measured: the highest pack voltage {top:.2f} V at <= {MAX_CELL_V} V a cell"
        )
    return _figure(profile_cells, f"profile: nominal {profile_v:g} V at 3.7 V a cell")


def _pole_pairs(params: Mapping[str, float], setting: int) -> dict[str, Any]:
    for name in POLE_PARAMS:
        v = params.get(name)
        if v is not None and v >= 2:
            return _figure(int(v) // 2, f"parameter {name} {int(v)} (poles / 2)")
    why = (
        "the replay's --pole-pairs"
        if setting != 1
        else "the replay's setting (default 1: ESC rpm read as mechanical; --pole-pairs N)"
    )
    return _figure(setting, why + "; the log has no motor-pole parameter")


def _motors(params: Mapping[str, float], tally: FlightTally) -> dict[str, Any]:
    rotors = params.get("CA_ROTOR_COUNT")
    if rotors is not None and rotors >= 1:
        return _figure(int(rotors), "parameter CA_ROTOR_COUNT")
    frame = params.get("FRAME_CLASS")
    if frame is not None and int(frame) in FRAME_CLASS_MOTORS:
        return _figure(FRAME_CLASS_MOTORS[int(frame)], f"parameter FRAME_CLASS {int(frame)}")
    if tally.vehicle_type in MAV_TYPE_MOTORS:
        name = MAV_TYPE_NAMES.get(tally.vehicle_type, str(tally.vehicle_type))
        return _figure(MAV_TYPE_MOTORS[tally.vehicle_type], f"HEARTBEAT type {name}")
    if tally.esc_channels:
        return _figure(tally.esc_channels, "ESC channels seen")
    return _figure(4, "profile: the paper's quadrotor")


def _from_autopilot_version(m: Mapping[str, Any]) -> dict[str, str | None]:
    """AUTOPILOT_VERSION's fields as identity strings (0 / empty: not said)."""
    out: dict[str, str | None] = {}
    uid2 = m.get("uid2")
    if isinstance(uid2, list) and any(uid2):
        out["autopilot_uid"] = "".join(f"{int(b) & 0xFF:02X}" for b in uid2)
    elif isinstance(m.get("uid"), int) and m["uid"]:
        out["autopilot_uid"] = f"{m['uid']:016X}"
    vendor, product = m.get("vendor_id") or 0, m.get("product_id") or 0
    if vendor or product:
        out["board"] = f"USB {vendor:04x}:{product:04x}"
    elif m.get("board_version"):
        out["board"] = f"board version {m['board_version']}"
    sw = m.get("flight_sw_version")
    if isinstance(sw, int) and sw:
        out["firmware"] = f"{(sw >> 24) & 0xFF}.{(sw >> 16) & 0xFF}.{(sw >> 8) & 0xFF}"
    return out


def recorded_autopilot_version(path: str | Path, topics: set[str]) -> Mapping[str, Any] | None:
    """The log's first AUTOPILOT_VERSION (its decoded JSON topic), None when it has none."""
    if AUTOPILOT_VERSION_TOPIC not in topics:
        return None
    from uav_energy.errors import LogFormatError
    from uav_energy.logfile.reader import LogReader

    try:
        with LogReader(path) as reader:
            for _, _, value in reader.json_messages(AUTOPILOT_VERSION_TOPIC):
                if isinstance(value, dict):
                    return value
    except LogFormatError:
        return None
    return None


def start_time_utc(path: str | Path, t0_ns: int | None, imported: bool) -> tuple[str | None, str]:
    """(the log's first message as an ISO 8601 UTC time, where that time came from), or
    (None, why not)."""
    if t0_ns is None:
        return None, "the log holds no message"
    origin = "the recording's Unix times (the recorder's clock)"
    if imported:
        base = _time_base(path)
        if base is None:
            return None, "the import did not say how it placed the log in time"
        if base.startswith("fallback"):
            return None, f"the log has no clock of its own: the import's time base is {base}"
        origin = f"the import's time base: {base}"
    when = datetime.fromtimestamp(t0_ns / 1e9, UTC)
    return when.isoformat(timespec="milliseconds").replace("+00:00", "Z"), origin


def _time_base(path: str | Path) -> str | None:
    from uav_energy.errors import LogFormatError
    from uav_energy.logfile.reader import LogReader

    try:
        with LogReader(path) as reader:
            for _, _, value in reader.json_messages(REPORT_TOPIC):
                if isinstance(value, dict) and isinstance(value.get("time_base"), str):
                    return str(value["time_base"])
    except LogFormatError:
        return None
    return None
