"""The bundled replay logs' exports, message for message: a refactoring of the ingest loop,
the sinks or the estimator must leave every exported message (topic, log time, publish time,
JSON bytes) as it was. The digests pin the exports of the code they were taken from; when an
export changes on purpose (a new field, a fix), the commit that changes it says why and takes
the new digest from the failure message."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

from uav_energy.estimator.config import MonitorConfig
from uav_energy.logfile.reader import LogReader
from uav_energy.missions import load_mission
from uav_energy.pipeline import replay_log
from uav_energy.sinks.export import PredictionExporter

ROOT = Path(__file__).resolve().parents[2]

GOLDEN = {
    # issue 17.5: the vehicle now comes down and disarms after the empty instant (598.64 s)
    # and the log ends 5 s after the disarm (607.5 s, was 603.6 s); each pack's BATTERY_STATUS
    # carries its own coulomb counter, so from the monitor's hand-over to pack 2 (294.1 s on)
    # consumed_measured_as and consumed_error_as are that pack's. Every other field of every
    # message before 598.7 s is as on the code of issue 15 (data_status and energy_status)
    "survey_drain.mcap": (
        "survey",
        ("1093ac7929396a47c06c1160a0b726a49d27b2960d81946d31b4ed55a7f96c3e", 18233),
    ),
    "paper_experiment.mcap": (
        "paper",
        ("d39207a15ec469db019c9d9d611312a2252fc69b2684ecaa3128539efb344a0f", 1803),
    ),
}


def export_digest(log: Path, mission: str, out: Path) -> tuple[str, int]:
    """sha256 over every exported message in file order, and how many there were."""
    with PredictionExporter(out, source="golden", metadata={"input": log.name}) as ex:
        replay_log(log, MonitorConfig(mission=load_mission(mission)), exporter=ex)
    h = hashlib.sha256()
    n = 0
    with LogReader(out) as r:
        for rec in r.records():
            h.update(rec.topic.encode() + b"\0")
            h.update(
                rec.log_time_ns.to_bytes(8, "little") + rec.publish_time_ns.to_bytes(8, "little")
            )
            h.update(len(rec.data).to_bytes(4, "little") + bytes(rec.data))
            n += 1
    return h.hexdigest(), n


@pytest.mark.parametrize("name", sorted(GOLDEN))
def test_the_bundled_logs_export_exactly_what_they_did(name, tmp_path):
    mission, expected = GOLDEN[name]
    digest, n = export_digest(ROOT / "replay_logs" / name, mission, tmp_path / "e.mcap")
    assert (digest, n) == expected, f"{name}: export now {digest!r}, {n} messages"
