"""The simulator's truth as an MCAP topic (/truth/state, /truth/summary), with jsonschemas.

Recorded beside the MAVLink stream so that tests and the accuracy tools can compare what
the monitor predicted with what actually happened, to floating-point precision; read back
by :func:`recorded_truth` from any log the simulator recorded.
"""

from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass
from typing import Any

from uav_energy.errors import LogFormatError
from uav_energy.logfile.reader import LogReader, LogSummary
from uav_energy.model.params import PHANTOM2_E300, to_profile_dict
from uav_energy.sim.flight import TruthSample

TRUTH_STATE_TOPIC = "/truth/state"
TRUTH_SUMMARY_TOPIC = "/truth/summary"

_NUM = {"type": ["number", "null"]}
_VEC = {"type": "array", "items": _NUM}

TRUTH_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "uav_energy.TruthState",
    "description": "The synthetic vehicle's true state (SI units; ENU metres; seconds since boot).",
    "type": "object",
    "properties": {
        "time_s": _NUM,
        "phase": {"type": "string"},
        "stage": {"type": "integer"},
        "target_index": {"type": "integer"},
        "position_m": _VEC,
        "velocity_m_s": _VEC,
        "pitch_rad": _NUM,
        "roll_rad": _NUM,
        "rotor_commands_rad_s": _VEC,
        "rotor_speeds_rad_s": _VEC,
        "rotor_accels_rad_s2": _VEC,
        "rotor_currents_a": _VEC,
        "rotor_voltages_v": _VEC,
        "comm_power_w": _NUM,
        "discharge_current_a": _NUM,
        "charge_current_a": _NUM,
        "harvested_power_w": _NUM,
        "dlc_distance_m": _NUM,
        "dlc_source_power_w": _NUM,
        "wind_force_n": _VEC,
        "external_force_n": _VEC,
        "packs": {
            "type": "array",
            "items": {
                "type": "object",
                "properties": {
                    "available_charge_as": _NUM,
                    "bound_charge_as": _NUM,
                    "role": {"type": "string"},
                    "voltage_v": _NUM,
                    "current_a": _NUM,
                    "consumed_charge_as": {
                        **_NUM,
                        "description": "the pack's own counter: net charge drawn since start",
                    },
                    "consumed_energy_j": _NUM,
                },
            },
        },
        "active_pack": {"type": "integer"},
        "consumed_charge_as": _NUM,
        "consumed_energy_j": _NUM,
        "empty_time_s": _NUM,
        "armed": {"type": "boolean"},
    },
    "required": ["time_s", "phase", "rotor_speeds_rad_s", "packs"],
}


def _profile_schema() -> dict[str, Any]:
    """The profile mapping (``to_profile_dict``): one object per group of SI numbers."""
    props: dict[str, Any] = {"name": {"type": "string"}, "pack_count": {"type": "integer"}}
    for group, values in to_profile_dict(PHANTOM2_E300).items():
        if isinstance(values, dict):
            props[group] = {"type": "object", "properties": {k: _NUM for k in values}}
    return {"type": "object", "properties": props}


TRUTH_SUMMARY_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "uav_energy.TruthSummary",
    "type": "object",
    "properties": {
        "empty_time_s": _NUM,
        "sim_time_s": _NUM,
        "consumed_charge_as": _NUM,
        "start_unix_ns": {"type": "integer"},
        "mission": {"type": "string"},
        "vehicle": {"type": "string"},
        "pack_count": {"type": "integer"},
        "current_mode": {"type": "string"},
        "vehicle_profile": {
            **_profile_schema(),
            "description": "the vehicle flown, as the profile keys --profile FILE.toml loads "
            "(SI; the pack count flown)",
        },
        "perturb_fraction": {
            **_NUM,
            "description": "the profile's parameters were drawn within +- this (0: as given)",
        },
        "seed": {"type": "integer"},
        "disarm_time_s": {
            **_NUM,
            "description": "on an empty pack: when the vehicle was down with its rotors stopped",
        },
        "mission_complete_time_s": {
            **_NUM,
            "description": "when the mission's last item was done (its leg and hold); null: "
            "not done, see mission_incomplete_reason",
        },
        "mission_complete_charge_as": {
            **_NUM,
            "description": "the charge drawn from all packs until then (discharge, before "
            "any DLC harvest)",
        },
        "mission_incomplete_reason": {"type": ["string", "null"]},
    },
    "required": ["empty_time_s", "start_unix_ns"],
}


def _clean(x: Any) -> Any:
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, list | tuple):
        return [_clean(v) for v in x]
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    return x


def truth_payload(s: TruthSample) -> dict[str, Any]:
    return _clean(asdict(s))


@dataclass(frozen=True)
class RecordedTruth:
    """What a simulator's log says happened (its last /truth/summary message)."""

    empty_time_s: float | None
    """Sim seconds since boot when y1 of the last pack reached 0; None if it never did."""
    start_unix_ns: int | None
    """Unix ns of the sim's boot (sim time 0), to put the times on the log's clock."""
    vehicle_profile: dict[str, Any] | None
    """The vehicle flown as profile keys (:func:`uav_energy.model.params.with_overrides`
    loads it), when the simulator recorded it."""


def _finite_or_none(value: object) -> float | None:
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    return float(value) if math.isfinite(value) else None


def recorded_truth(path: str | os.PathLike[str], summary: LogSummary) -> RecordedTruth | None:
    """The truth of a log the simulator recorded, from its /truth/summary topic; None for
    any other log (no such topic, or nothing readable on it). A damaged log gives what was
    read before the damage (the replay itself reports the damage)."""
    if not any(t.topic == TRUTH_SUMMARY_TOPIC and t.message_count for t in summary.topics):
        return None
    last: Any = None
    try:
        with LogReader(path) as reader:
            for _, _, value in reader.json_messages(TRUTH_SUMMARY_TOPIC):
                last = value
    except LogFormatError:
        pass
    if not isinstance(last, dict):
        return None
    start = last.get("start_unix_ns")
    profile = last.get("vehicle_profile")
    return RecordedTruth(
        _finite_or_none(last.get("empty_time_s")),
        start if isinstance(start, int) and not isinstance(start, bool) else None,
        profile if isinstance(profile, dict) else None,
    )
