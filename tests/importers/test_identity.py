"""The vehicle's identity as each log format states it, carried by the import into the MCAP
metadata (``vehicle_*``), on the real logs of ../shared/logs and on the formats' own lines."""

from __future__ import annotations

from pathlib import Path

import pytest

from uav_energy.importers import identity, import_log
from uav_energy.importers.report import ReportBuilder
from uav_energy.logfile.reader import LogReader

LOGS = Path(__file__).resolve().parents[2].parent / "shared" / "logs"
REAL = {
    "px4_v1.9_uavcan_quad_esc_rpm_auterion.ulg": {
        "vehicle_autopilot_uid": "000100000000383938303138510c00430026",
        "vehicle_board": "PX4_FMU_V3 V30",
        "vehicle_firmware": "PX4 v1.9.0 beta (654ed4b9)",
    },
    "ardupilot_copter3.6.7_quad_mission_battery_discuss39722.bin": {
        "vehicle_autopilot_uid": "002F001F3337511137353832",
        "vehicle_board": "fmuv3",
        "vehicle_firmware": "ArduCopter V3.6.7 (38b8af17)",
    },
    "betaflight4.5.1_3s_quad_erpm_battery_bblhelper_btfl_004.bbl": {
        "vehicle_board": "DIAT FURYF4OSD",
        "vehicle_firmware": "Betaflight 4.5.1 (77d01ba3b) STM32F405",
    },
}


def builder() -> ReportBuilder:
    return ReportBuilder(source="s", format="dataflash", output="o")


@pytest.mark.parametrize("name", sorted(REAL))
def test_a_real_logs_identity_reaches_the_imported_metadata(name, tmp_path):
    src = LOGS / name
    if not src.exists():
        pytest.skip("the real logs in ../shared/logs are not here")
    if name.endswith(".bbl"):
        pytest.importorskip("orangebox")
    import_log(src, tmp_path / "out.mcap")
    with LogReader(tmp_path / "out.mcap") as r:
        meta = r.summary().metadata
    got = {k: v for k, v in meta.items() if k.startswith("vehicle_")}
    assert got == REAL[name]


def test_the_dataflash_banner_gives_firmware_board_and_uid_and_nothing_else_does():
    r = builder()
    for text in (
        "u-blox 1 HW: 00080000 SW: EXT CORE 3.01 (d080e3)",
        "Frame: QUAD",
        "ArduCopter V4.5.7 (2a3dc4b7)",
        "CubeOrange 00400027 3331510B 37383639",
        "ArduCopter V9.9.9 (a later boot's banner)",
    ):
        identity.from_dataflash_text(text, r)
    assert r.identity == {
        "firmware": "ArduCopter V4.5.7 (2a3dc4b7)",
        "board": "CubeOrange",
        "autopilot_uid": "004000273331510B37383639",
    }


def test_px4_release_numbers_read_as_versions():
    assert identity.px4_release(0x010E03FF) == "1.14.3"
    assert identity.px4_release(0x01090080) == "1.9.0 beta"
    assert identity.px4_release(0) is None


def test_identity_values_are_one_line_and_unknown_keys_are_refused():
    r = builder()
    r.identify("name", "my\nquad  one")
    r.identify("serial", None)
    r.identify("board", "   ")
    assert r.identity == {"name": "my quad one"}
    assert r.identity_metadata() == {"vehicle_name": "my quad one"}
    with pytest.raises(ValueError):
        r.identify("colour", "red")
