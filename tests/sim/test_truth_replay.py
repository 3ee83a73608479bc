"""replay reads the truth from the /truth/summary topic of any log the simulator recorded
(the log's metadata stays the first choice), so a benchmark of perturbed flights gets the
accuracy figures and the vehicle flown from replay's JSON alone."""

from __future__ import annotations

import json

import pytest

from tests.cli_guard import run_cli
from uav_energy.estimator.config import MonitorConfig
from uav_energy.logfile.reader import LogReader
from uav_energy.logfile.writer import LogWriter
from uav_energy.missions import load_mission
from uav_energy.model.params import PHANTOM2_E300, with_overrides
from uav_energy.pipeline import replay_log
from uav_energy.sim.flight import SimOptions
from uav_energy.sim.perturb import perturbed_vehicle
from uav_energy.sim.truth_topic import TRUTH_SUMMARY_SCHEMA, TRUTH_SUMMARY_TOPIC
from uav_energy.sim.vehicle import SyntheticVehicle, VehicleConfig

V = PHANTOM2_E300


def test_a_recorded_perturbed_surveys_truth_gives_replays_json_its_accuracy(tmp_path):
    rec = tmp_path / "x.mcap"
    sim = ["sim", "--mission", "survey", "--speed", "0", "--packs", "1", "--perturb", "0.15"]
    sim += ["--seed", "1", "--record", str(rec), "--quiet", "--connect", "udpout:127.0.0.1:9"]
    assert run_cli(sim).code == 0
    with LogReader(rec) as r:
        assert "truth_empty_time_s" not in r.summary().metadata  # only the topic has it
        [(_, _, truth)] = list(r.json_messages(TRUTH_SUMMARY_TOPIC))
    drawn = with_overrides(perturbed_vehicle(V, 0.15, 1), {"pack_count": 1})
    assert with_overrides(V, truth["vehicle_profile"]) == drawn
    assert truth["empty_time_s"] > 100.0

    out = run_cli(["replay", str(rec), "--headless", "--json"], inputs=[rec])
    assert out.code == 0, out.stderr
    summary = json.loads(out.stdout)
    assert summary["truth_empty_time_s"] == pytest.approx(truth["empty_time_s"], abs=1e-9)
    assert summary["truth_profile"] == truth["vehicle_profile"]
    assert summary["max_abs_error_pct_after_20pct"] is not None
    for key in ("20%", "50%", "80%"):
        predicted = summary["predicted_end_at"][key]
        assert summary["predicted_end_error_pct"][key] == pytest.approx(
            100.0 * (predicted - truth["empty_time_s"]) / truth["empty_time_s"]
        )


def _log(path, *, metadata, empty_time_s, boot_offset_s):
    """A short simulator recording with a /truth/summary saying ``empty_time_s`` (sim time),
    the sim having booted ``boot_offset_s`` after the log's first message."""
    sim = SyntheticVehicle(
        V,
        load_mission("paper"),
        SimOptions(),
        VehicleConfig(connect="udpout:127.0.0.1:9", speed=0.0, duration_s=3.0, start_unix_s=1.8e9),
    )
    with LogWriter(path, source="test", metadata=metadata) as w:
        sim.writer = w
        summary = sim.run()
        sim.write_truth_summary(summary)
        payload = {
            "empty_time_s": empty_time_s,
            "start_unix_ns": sim.unix_ns(boot_offset_s),
            "vehicle_profile": summary.vehicle_profile,
        }
        t = sim.unix_ns(3.0)
        w.write_json(
            TRUTH_SUMMARY_TOPIC,
            "uav_energy.TruthSummary",
            TRUTH_SUMMARY_SCHEMA,
            payload,
            t,
            publish_time_ns=t,
        )
    sim.link.close()
    return path


def test_the_truth_summary_is_read_on_the_logs_clock_and_the_metadata_comes_first(tmp_path):
    config = MonitorConfig(mission=load_mission("paper"))
    topic_only = _log(tmp_path / "a.mcap", metadata={}, empty_time_s=2.0, boot_offset_s=0.5)
    s = replay_log(topic_only, config)
    assert s.truth_empty_time_s == pytest.approx(2.5, abs=1e-9)  # its last summary, shifted
    assert s.truth_profile is not None and with_overrides(V, s.truth_profile) == V
    both = _log(
        tmp_path / "b.mcap",
        metadata={"truth_empty_time_s": "1.25"},
        empty_time_s=2.0,
        boot_offset_s=0.0,
    )
    assert replay_log(both, config).truth_empty_time_s == 1.25


def test_a_log_without_the_topic_has_no_truth(tmp_path):
    path = tmp_path / "plain.mcap"
    sim = SyntheticVehicle(
        V,
        load_mission("paper"),
        SimOptions(),
        VehicleConfig(connect="udpout:127.0.0.1:9", speed=0.0, duration_s=2.0),
    )
    with LogWriter(path, source="test") as w:
        sim.writer = w
        sim.run()  # no write_truth_summary: a recording stopped before its end
    sim.link.close()
    s = replay_log(path, MonitorConfig(mission=load_mission("paper")))
    assert s.truth_empty_time_s is None and s.truth_profile is None
