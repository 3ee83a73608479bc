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
    # issue 17: the monitor learns the vehicle (the current model against the measured
    # battery current, each pack from its own reports, /energy/model messages, the 90% band
    # from the filters' covariances), on logs regenerated for issue 17.5 (the vehicle comes
    # down and disarms after empty; each pack reports its own coulomb counter; the truth's
    # vehicle profile holds the new [avionics] group). Taken on the final filters (the
    # current filter's covariance update P - k s k^T moved the last digits). Issue 18 adds
    # one field, load_source ("esc rpm" on both logs): every other field of every message
    # was compared with the export before it and is the same. Issue 18 (the current filter
    # compares window means): the filter learns from windows of reports, so fewer
    # /energy/model messages (survey 540 -> 393, paper 57 -> 54), two new fields there
    # (current.windows, current.start_scale), and the predictions move: remaining_flight_time_s
    # by at most 0.63 s on either log (of up to ~900-990 s), consumed_model_as by at most
    # 21.6 As (survey, of 58915 As) and 1.1 As (paper), the time to the reserve by at most
    # 2.8 s and 3.8 s, the band's ends by at most 1.8 s (survey) and 6.5 s (paper).
    "survey_drain.mcap": (
        "survey",
        ("6dc0a6a6fbba17d2561f17d45f9dfd0a611cce8313fbe16843a4f1f3e2f02903", 18626),
    ),
    "paper_experiment.mcap": (
        "paper",
        ("03438705ef09df08b396d16ab571e8a1d0aa5ab6a3b707b5a6315b0449876dc4", 1857),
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
