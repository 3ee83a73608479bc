"""The row from a replay summary: the per-phase figures, the vehicle's identity and the
start time are read from the summary's ``phases``, ``vehicle`` and ``start_time_utc`` when
it gives them, and left null with a reason when it does not; the import of pyarrow and Dask
stays inside the fleet package."""

from __future__ import annotations

import ast
import json
from datetime import UTC, datetime
from pathlib import Path

import pytest

from uav_energy.fleet.schema import PHASES, vehicle_id
from uav_energy.fleet.summary_row import (
    NOT_IN_SUMMARY,
    PackFigures,
    pack_not_found,
    row_fields,
)
from uav_energy.pipeline import RunSummary

SRC = Path(__file__).resolve().parents[2] / "src" / "uav_energy"
NO_PACK = pack_not_found("pack health", "not identifiable: the log has no battery report")


def _summary_with_phases() -> RunSummary:
    s = RunSummary(source="a.mcap", log_duration_s=300.0, consumed_model_as=9000.0)
    figures = {"time_s": 10.0, "energy_j": 2000.0, "charge_as": 180.0}
    s.phases = {  # type: ignore[attr-defined]
        p: {k: v * (i + 1) for k, v in figures.items()} for i, p in enumerate(PHASES)
    }
    s.phases["hover"].update(mean_current_a=18.5, mean_power_w=205.0)  # type: ignore[attr-defined]
    s.vehicle = {  # type: ignore[attr-defined]
        "system_id": 3,
        "autopilot_uid": None,
        "board": "CubeOrange",
        "serial": "",
        "cell_count": {"value": 4, "origin": "BATT_CELLS"},
    }
    s.start_time_utc = "2026-05-01T09:30:00+00:00"  # type: ignore[attr-defined]
    s.airborne_s, s.distance_m, s.energy_j = 280.0, 1500.0, 1.0e5  # type: ignore[attr-defined]
    s.charge_as, s.model_energy_j, s.model_charge_as = 8000.0, 1.1e5, 8800.0  # type: ignore[attr-defined]
    return s


def test_the_phases_vehicle_and_start_time_of_the_summary_fill_their_columns():
    row = row_fields(_summary_with_phases(), followed_system_id=1, pack=NO_PACK)
    for i, phase in enumerate(PHASES):
        assert row[f"{phase}_time_s"] == pytest.approx(10.0 * (i + 1))
        assert row[f"{phase}_energy_j"] == pytest.approx(2000.0 * (i + 1))
        assert row[f"{phase}_charge_as"] == pytest.approx(180.0 * (i + 1))
    assert (row["hover_current_a"], row["hover_power_w"]) == (18.5, 205.0)
    # the summary's system id wins over the one the monitor followed; "" is no serial
    assert (row["system_id"], row["board"], row["serial"]) == (3, "CubeOrange", None)
    assert row["vehicle_id"] == "CubeOrange-sys3"
    assert row["start_time"] == datetime(2026, 5, 1, 9, 30, tzinfo=UTC)
    assert (row["airborne_s"], row["distance_m"], row["energy_j"]) == (280.0, 1500.0, 1.0e5)
    assert (row["charge_as"], row["model_energy_j"], row["model_charge_as"]) == (
        8000.0,
        1.1e5,
        8800.0,
    )
    assert row["consumed_model_as"] == 9000.0  # the whole log's, by the replay's own name
    why = json.loads(row["not_available"])
    assert not any(k.startswith(PHASES) for k in why)
    assert "start_time" not in why and "energy_j" not in why


def test_a_summary_without_them_leaves_the_columns_null_and_says_why():
    row = row_fields(
        RunSummary(source="a.mcap", log_duration_s=60.0), followed_system_id=7, pack=NO_PACK
    )
    why = json.loads(row["not_available"])
    for name in ("hover_time_s", "cruise_energy_j", "hover_power_w", "start_time", "energy_j"):
        assert row[name] is None and why[name] == NOT_IN_SUMMARY
    assert row["system_id"] == 7 and row["vehicle_id"] == "sys7"


def test_a_nan_is_not_a_figure():
    s = RunSummary(source="a.mcap", log_duration_s=60.0, consumed_model_as=float("nan"))
    assert row_fields(s, followed_system_id=None, pack=NO_PACK)["consumed_model_as"] is None


def test_the_vehicle_id_is_the_best_identity_the_log_gives():
    assert vehicle_id(1, "0x1234", "Pixhawk6", "SN9") == "0x1234"
    assert vehicle_id(1, None, "Pixhawk6", "SN9") == "SN9"
    assert vehicle_id(1, None, "Pixhawk6", None) == "Pixhawk6-sys1"
    assert vehicle_id(None, None, "Pixhawk6", None) == "Pixhawk6"
    assert vehicle_id(2, None, None, None) == "sys2"
    assert vehicle_id(None, None, None, None) == "unknown"


def _imports(path: Path) -> tuple[set[str], set[str]]:
    """Top-level modules ``path`` imports at module level, and anywhere."""
    tree = ast.parse(path.read_text(encoding="utf-8"))

    def names(nodes) -> set[str]:  # type: ignore[no-untyped-def]
        out: set[str] = set()
        for node in nodes:
            if isinstance(node, ast.Import):
                out.update(a.name.split(".")[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
                out.add(node.module.split(".")[0])
        return out

    return names(tree.body), names(ast.walk(tree))


def test_the_fleet_extra_is_imported_only_when_used_and_dask_only_by_the_engine():
    optional = {"pyarrow", "dask", "distributed"}
    users = []
    for path in SRC.rglob("*.py"):
        top, anywhere = _imports(path)
        rel = path.relative_to(SRC).as_posix()
        assert not (top & optional), f"{rel} imports {top & optional} when it is imported"
        if anywhere & {"dask", "distributed"}:
            users.append(rel)
    assert users == ["fleet/engine.py"]


def test_the_pack_columns_say_which_estimator_gave_them_and_why_a_figure_is_missing():
    summary = RunSummary(source="a.mcap", log_duration_s=60.0)
    pack = PackFigures(
        "pack health",
        capacity_as=30000.0,
        capacity_std_as=None,
        internal_resistance_note="not identifiable: the current barely varies",
        capacity_note="from 12 steps of the remaining %",
    )
    row = row_fields(summary, followed_system_id=1, pack=pack)
    why = json.loads(row["not_available"])
    assert (row["pack_from"], row["capacity_as"], row["capacity_std_as"]) == (
        "pack health",
        30000.0,
        None,
    )
    assert why["capacity_std_as"] == "pack health: the figure has no standard error"
    assert row["internal_resistance_ohm"] is None
    assert why["internal_resistance_ohm"] == (
        "pack health: not identifiable: the current barely varies"
    )
    assert row["capacity_note"] == "from 12 steps of the remaining %"
