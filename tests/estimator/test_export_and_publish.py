"""The export follows Foxglove's conventions and names what the issue asks for; predictions
are published back over MAVLink; a damaged log replays what it can and says where it stopped."""

from __future__ import annotations

import json
import socket
import sys
from pathlib import Path

import jsonschema
from mcap.reader import make_reader

from tests.cli_guard import run_process
from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.mavlink.dialect import mavlink
from uav_energy.missions import load_mission
from uav_energy.pipeline import replay_log
from uav_energy.sinks.export import PredictionExporter
from uav_energy.sinks.publish import PredictionPublisher

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "replay_logs" / "paper_experiment.mcap"
SURVEY = ROOT / "replay_logs" / "survey_drain.mcap"
REQUIRED = [
    "remaining_flight_time_s",
    "remaining_flight_time_to_reserve_s",
    "mission_remaining_time_s",
    "mission_remaining_energy_j",
    "mission_feasible",
    "mission_margin_s",
    "available_charge_as",
    "bound_charge_as",
    "battery_current_a",
    "dlc_harvested_power_w",
    "dlc_required_source_power_w",
]


def test_export_has_the_prediction_fields_with_jsonschemas_and_unix_ns_times(tmp_path):
    out = tmp_path / "pred.mcap"
    with PredictionExporter(out, source="test") as ex:
        # the survey's mission is infeasible from the start: an alert is raised at once
        replay_log(SURVEY, MonitorConfig(mission=load_mission("survey")), end_s=10.0, exporter=ex)
    seen = set()
    with open(out, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            assert channel.message_encoding == "json" and schema.encoding == "jsonschema"
            payload = json.loads(message.data)
            jsonschema.validate(payload, json.loads(schema.data))
            assert 1.7e18 < message.log_time < 2.0e18
            seen.add(channel.topic)
            if channel.topic == "/energy/prediction":
                assert set(REQUIRED) <= set(payload)
    assert {"/energy/prediction", "/energy/motors", "/energy/battery", "/energy/alerts"} <= seen


def test_predictions_are_published_as_battery_status_and_named_values():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as gcs:
        gcs.bind(("127.0.0.1", 0))
        gcs.settimeout(2.0)
        pub = PredictionPublisher(f"udpout:127.0.0.1:{gcs.getsockname()[1]}", system_id=1)
        mon = EnergyMonitor(MonitorConfig(mission=load_mission("paper")))
        replay_log(
            PAPER,
            mon.config,
            end_s=12.0,
            monitor=mon,
            sinks=[pub],
        )
        parser = mavlink.MAVLink(None)
        got = {}
        try:
            while True:
                for m in parser.parse_buffer(gcs.recvfrom(4096)[0]) or []:
                    got.setdefault(m.get_type(), []).append(m)
        except TimeoutError:
            pass
        pub.close()
    batt = got["BATTERY_STATUS"][-1]
    assert batt.get_srcComponent() == 191
    assert abs(batt.time_remaining - mon.latest.remaining_flight_time_s) < 15  # published at 1 Hz
    names = {m.name for m in got["NAMED_VALUE_FLOAT"]}
    assert {"t_rem", "t_resv", "mis_marg"} <= names


def test_a_truncated_log_replays_what_it_can_then_fails_with_a_clear_error(tmp_path):
    cut = tmp_path / "cut.mcap"
    data = PAPER.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    out = run_process(
        [
            sys.executable,
            "-m",
            "uav_energy",
            "replay",
            str(cut),
            "--headless",
            "--mission",
            "paper",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 2
    err = out.stderr.strip().splitlines()[-1]
    assert (
        err.startswith("uav-energy: error:") and str(cut) in err and "Traceback" not in out.stderr
    )
    assert "frames / samples / predictions" in out.stdout
    frames = int(out.stdout.split("frames / samples / predictions")[1].split("/")[0])
    assert frames > 1000


def test_missing_and_empty_logs_get_one_line_errors(tmp_path):
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    for path in (tmp_path / "nope.mcap", empty):
        out = run_process(
            [sys.executable, "-m", "uav_energy", "replay", str(path), "--headless"],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert out.returncode != 0 and "Traceback" not in out.stderr
        assert len(out.stderr.strip().splitlines()) == 1 and str(path) in out.stderr
