"""Which vehicle flew and when (issue 20's row keys, issue 18's 'each value with its origin'):
the identity from the log's metadata, AUTOPILOT_VERSION and parameters; cells, pole pairs
and motors each with where they came from; the start time only from a real clock."""

from __future__ import annotations

import pytest

from uav_energy.estimator.phases import FlightTally
from uav_energy.importers.report import REPORT_SCHEMA_NAME, REPORT_TOPIC
from uav_energy.log_identity import start_time_utc, vehicle_identity
from uav_energy.logfile.writer import LogWriter


def tally(**kw) -> FlightTally:  # type: ignore[no-untyped-def]
    base = dict(
        phases=None,
        airborne_s=0.0,
        airborne_from="",
        distance_m=None,
        energy_j=None,
        charge_as=None,
        model_energy_j=0.0,
        model_charge_as=0.0,
        measured_s=0.0,
        ended_landed=False,
    )
    return FlightTally(**{**base, **kw})  # type: ignore[arg-type]


def identify(t: FlightTally, metadata=None, av=None, pole_pairs=1):  # type: ignore[no-untyped-def]
    return vehicle_identity(
        metadata or {},
        av,
        t,
        profile_cells=3,
        profile_voltage_v=11.1,
        pole_pairs_setting=pole_pairs,
    )


def test_parameters_give_the_description_with_their_names_as_origin():
    v, _ = identify(
        tally(
            system_id=1,
            params={"SYSID_THISMAV": 7, "BAT_N_CELLS": 6, "MOT_POLE_COUNT": 14, "FRAME_CLASS": 2},
        )
    )
    assert v["system_id"] == 7  # the vehicle's parameter, not the importer's frame id
    assert v["cell_count"] == {"value": 6, "origin": "parameter BAT_N_CELLS"}
    assert v["pole_pairs"]["value"] == 7 and "MOT_POLE_COUNT 14" in v["pole_pairs"]["origin"]
    assert v["motor_count"] == {"value": 6, "origin": "parameter FRAME_CLASS 2"}


def test_without_parameters_the_heartbeat_the_esc_channels_the_voltage_and_the_profile_say():
    v, _ = identify(tally(vehicle_type=13, max_voltage_v=16.38), pole_pairs=7)
    assert v["motor_count"] == {"value": 6, "origin": "HEARTBEAT type HEXAROTOR"}
    assert v["cell_count"]["value"] == 4 and v["cell_count"]["origin"].startswith("measured")
    assert v["pole_pairs"]["value"] == 7 and "--pole-pairs" in v["pole_pairs"]["origin"]
    v, _ = identify(tally(vehicle_type=1, esc_channels=8))
    assert v["motor_count"] == {"value": 8, "origin": "ESC channels seen"}
    assert v["cell_count"] == {"value": 3, "origin": "profile: nominal 11.1 V at 3.7 V a cell"}
    v, _ = identify(tally())
    assert v["motor_count"]["origin"].startswith("profile")
    assert v["pole_pairs"]["value"] == 1 and "default 1" in v["pole_pairs"]["origin"]


def test_the_imported_metadata_and_autopilot_version_give_the_identity():
    meta = {"vehicle_board": "fmuv3", "vehicle_firmware": "ArduCopter V3.6.7 (38b8af17)"}
    av = {
        "uid": 0,
        "uid2": [1, 2, 0xAB] + [0] * 15,
        "vendor_id": 0x26AC,
        "product_id": 0x11,
        "flight_sw_version": 0x01090080,
    }
    v, why = identify(tally(system_id=1, params={"BRD_SERIAL_NUM": 4242.0}), meta, av)
    assert v["board"] == "fmuv3"  # the log's own name before the USB ids
    assert v["autopilot_uid"] == "0102AB" + "00" * 15
    assert v["firmware"] == "ArduCopter V3.6.7 (38b8af17)"
    assert v["serial"] == "4242"
    assert v["system_id"] == 1
    assert set(why) == {"vehicle.name"}  # only the craft name is not said
    v, why = identify(tally(system_id=1, params={"BRD_SERIAL_NUM": 0.0}), {}, {"uid": 0x1234})
    assert v["autopilot_uid"] == "0000000000001234" and v["serial"] is None
    assert "BRD_SERIAL_NUM" in why["vehicle.serial"]
    assert set(why) == {"vehicle.serial", "vehicle.board", "vehicle.firmware", "vehicle.name"}


def _imported_log(path, time_base: str):  # type: ignore[no-untyped-def]
    with LogWriter(path, source="test", metadata={"import_format": "ulog"}) as w:
        w.write_json(REPORT_TOPIC, REPORT_SCHEMA_NAME, {}, {"time_base": time_base}, 1)
    return path


def test_the_start_time_needs_a_clock_of_the_log(tmp_path):
    t0 = 1_557_756_559_599_384_000
    iso, origin = start_time_utc(_imported_log(tmp_path / "a.mcap", "GPS UTC: ..."), t0, True)
    assert iso == "2019-05-13T14:09:19.599Z" and "GPS UTC" in origin
    fallback = "fallback: Unix 0 + time since boot (no GPS UTC time in the log)"
    iso, why = start_time_utc(_imported_log(tmp_path / "b.mcap", fallback), 31_985_378_000, True)
    assert iso is None and "no clock of its own" in why
    iso, origin = start_time_utc(tmp_path / "none.mcap", 1_800_000_000 * 10**9, False)
    assert iso == "2027-01-15T08:00:00.000Z" and "recorder" in origin


def test_added_metadata_is_merged_and_reserved_keys_are_refused(tmp_path):
    from uav_energy.errors import InputError
    from uav_energy.logfile.reader import LogReader

    with LogWriter(tmp_path / "m.mcap", source="test", metadata={"a": "1"}) as w:
        w.write_json("/x", "x", {}, {"v": 1}, 5)
        w.add_metadata({"vehicle_board": "fmuv3", "a": "2"})
        with pytest.raises(InputError, match="reserved"):
            w.add_metadata({"source": "other"})
    with LogReader(tmp_path / "m.mcap") as r:
        meta = r.summary().metadata
    assert meta["vehicle_board"] == "fmuv3" and meta["a"] == "2" and meta["source"] == "test"


def test_a_recordings_autopilot_version_and_parameters_name_the_vehicle(tmp_path):
    """(a tlog or a live recording: no import metadata, the frames say it)"""
    from uav_energy.estimator.config import MonitorConfig
    from uav_energy.mavlink import encode
    from uav_energy.mavlink.recorder import FrameRecorder
    from uav_energy.pipeline import replay_log

    t0 = 1_800_000_000 * 10**9
    path = tmp_path / "rec.mcap"
    with LogWriter(path, source="test") as w:
        rec = FrameRecorder(w)
        heartbeat = encode.vehicle_heartbeat(mav_type=13, autopilot=3, custom_mode=0, armed=True)
        rec.emit_message(heartbeat, t0)
        rec.emit_message(encode.autopilot_version(uid=0x55AE), t0 + 1000)
        rec.emit_message(encode.param_value("BRD_SERIAL_NUM", 1234.0, 0, 1), t0 + 2000)
    s = replay_log(path, MonitorConfig())
    v = s.vehicle
    assert v["autopilot_uid"] == "00000000000055AE"
    assert v["firmware"] == "1.0.0"
    assert v["serial"] == "1234"
    assert v["system_id"] == 1
    assert v["motor_count"] == {"value": 6, "origin": "HEARTBEAT type HEXAROTOR"}
    assert s.start_time_utc == "2027-01-15T08:00:00.000Z"
