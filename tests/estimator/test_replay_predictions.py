"""The monitor on the simulator's logs, where the truth is known."""

from __future__ import annotations

import dataclasses
import itertools
import threading
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from uav_energy.estimator.config import MonitorConfig
from uav_energy.missions import load_mission
from uav_energy.paper.experiment import run_experiment
from uav_energy.pipeline import replay_log
from uav_energy.sinks.base import Callback
from uav_energy.sinks.export import PredictionExporter

ROOT = Path(__file__).resolve().parents[2]
SURVEY = ROOT / "replay_logs" / "survey_drain.mcap"
PAPER = ROOT / "replay_logs" / "paper_experiment.mcap"


@pytest.fixture(scope="module")
def survey_run():
    preds = []
    summary = replay_log(
        SURVEY,
        MonitorConfig(mission=load_mission("survey")),
        sinks=[Callback(lambda e: preds.append(e.prediction))],
    )
    return summary, preds


def test_draining_log_predicts_the_truth_flight_time_within_2_percent_from_20_percent_on(
    survey_run,
):
    summary, preds = survey_run
    truth = summary.truth_empty_time_s
    assert truth == pytest.approx(598.64, abs=0.01)
    late = [p for p in preds if p.elapsed_s >= 0.2 * truth and p.elapsed_s <= truth]
    errors = [abs(p.predicted_flight_end_s - truth) / truth for p in late]
    assert len(errors) > 4000
    assert max(errors) < 0.02
    assert summary.max_abs_error_pct_after_20pct == pytest.approx(100 * max(errors), rel=1e-9)


def test_predictions_come_at_least_10_per_second_of_source_time(survey_run):
    _, preds = survey_run
    span = (preds[-1].time_ns - preds[0].time_ns) / 1e9
    assert len(preds) / span >= 9.99
    assert all(b.time_ns > a.time_ns for a, b in itertools.pairwise(preds))


def test_no_prediction_carries_nan(survey_run):
    _, preds = survey_run
    for p in preds[::50]:
        assert not p.nan_fields()


def test_model_consumed_charge_tracks_the_measured_one(survey_run):
    """The measured charge is the packs' own counters summed (each pack reports its own since
    issue 17.5). The learnt model is fitted at steady instants; across the transients it is
    not, and on the matched vehicle it draws 0.47% more than measured (with --adapt off, the
    matched model is exact: the next test)."""
    summary, _ = survey_run
    assert abs(summary.consumed_error_as) < 0.01 * summary.consumed_measured_as
    assert summary.consumed_measured_as == pytest.approx(58662.0, rel=0.001)  # two packs


def test_the_matched_profile_trusted_draws_exactly_the_measured_charge():
    summary = replay_log(SURVEY, MonitorConfig(mission=load_mission("survey"), adapt=False))
    assert abs(summary.consumed_error_as) < 0.001 * summary.consumed_measured_as


def test_band_says_insufficient_data_first_then_shrinks(survey_run):
    _, preds = survey_run
    early = [p for p in preds if p.elapsed_s < 4.0]
    assert all(p.remaining_flight_time_band_s is None for p in early)
    assert all(
        p.data_status in ("insufficient data",) or p.data_status.startswith("stale")
        for p in early[5:]
    )

    def width(p):
        b = p.remaining_flight_time_band_s
        return b.high - b.low

    # the band shrinks as the evidence accumulates (in seconds: what is uncertain is mostly
    # charge, a part of what is left that grows as what is left shrinks)
    at = {round(p.elapsed_s): p for p in preds}
    assert width(at[30]) > width(at[120]) > width(at[400])
    for t in (30, 120, 400):
        b = at[t].remaining_flight_time_band_s
        assert b.low <= at[t].remaining_flight_time_s <= b.high


def test_mission_prediction_at_the_start_of_the_paper_flight_is_the_models():
    preds = []
    replay_log(
        PAPER,
        MonitorConfig(mission=load_mission("paper")),
        end_s=0.5,
        sinks=[Callback(lambda e: preds.append(e.prediction))],
    )
    first = next(p for p in preds if p.mission_remaining_time_s is not None)
    res = run_experiment()
    want_t = float(res.plan.travel_time_s) + 20.0
    assert first.mission_remaining_time_s == pytest.approx(want_t - first.elapsed_s, abs=0.15)
    want_q = res.travel_charge_as + res.hover_comm_charge_as
    assert first.mission_remaining_charge_as == pytest.approx(want_q, rel=0.01)
    assert first.mission_feasible is True and first.mission_margin_s > 100


def _replay_preds(path, **kw):
    preds = []
    replay_log(
        path,
        MonitorConfig(mission=load_mission("paper")),
        sinks=[Callback(lambda e: preds.append(e.prediction))],
        **kw,
    )
    return preds


@settings(
    max_examples=4, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(start=st.floats(0.0, 20.0), length=st.floats(5.0, 30.0))
def test_export_then_replay_gives_the_same_predictions(tmp_path_factory, start, length):
    out = tmp_path_factory.mktemp("rt") / "export.mcap"
    first = []
    with PredictionExporter(out, source="test", copy_input=True) as ex:
        replay_log(
            PAPER,
            MonitorConfig(mission=load_mission("paper")),
            start_s=start,
            end_s=start + length,
            exporter=ex,
            sinks=[Callback(lambda e: first.append(e.prediction))],
        )
    # the export holds the input from the log's start (the warm-up before the window too):
    # replayed with the same start, it gives the same predictions
    again = _replay_preds(out, start_s=start or None)
    assert len(again) == len(first)
    for a, b in zip(first, again, strict=True):
        assert dataclasses.asdict(a) == dataclasses.asdict(b)


def test_replay_gc_settings_are_restored_and_a_callers_own_freeze_is_left_alone() -> None:
    import gc

    from uav_energy.gc_policy import fewer_collections as _fewer_collections

    before = gc.get_threshold()
    with _fewer_collections():
        assert gc.get_threshold()[0] >= 20_000
        assert gc.get_freeze_count() > 0
        with _fewer_collections():  # overlapping replays: the outer one restores
            pass
        assert gc.get_threshold()[0] >= 20_000
    assert gc.get_threshold() == before and gc.get_freeze_count() == 0
    gc.freeze()  # the caller froze its own objects: they stay frozen
    try:
        frozen = gc.get_freeze_count()
        with _fewer_collections():
            pass
        assert gc.get_freeze_count() == frozen and gc.get_threshold() == before
    finally:
        gc.unfreeze()


def test_read_ahead_batches_hand_on_every_item_then_the_readers_error():
    """A replay as fast as possible reads and decodes frames a batch at a time: the items
    read before a damaged part are all handed on, in order, before its error."""
    from uav_energy.errors import LogFormatError
    from uav_energy.ingest import ReadAhead as _ReadAhead

    def damaged(n):
        yield from range(n)
        raise LogFormatError("log.mcap", 1234, "the chunk is cut short")

    got = []
    with pytest.raises(LogFormatError, match="byte 1234"):
        for batch in _ReadAhead(damaged(10), 4):
            got.append(batch)
    assert got == [[0, 1, 2, 3], [4, 5, 6, 7], [8, 9]]
    assert list(_ReadAhead(iter(range(5)), 1)) == [[0], [1], [2], [3], [4]]


def test_a_stopped_replay_replays_every_frame_it_read_and_counts_nothing_more(tmp_path):
    """Ctrl-C (the stop event) ends the read-ahead after the batch in use: the decoder's
    reject counts cover exactly the frames replayed (every other frame here has an
    implausible rpm), and a paced replay reads nothing ahead."""
    from uav_energy.logfile.writer import LogWriter
    from uav_energy.mavlink.dialect import mavlink

    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    path = tmp_path / "rotors.mcap"
    with LogWriter(path, source="test") as w:
        for i in range(1000):
            rpm = [60000] * 4 if i % 2 else [5000] * 4  # 60,000 rpm: 6283 rad/s, implausible
            m = mavlink.MAVLink_esc_telemetry_1_to_4_message(
                [25] * 4, [1000] * 4, [1500] * 4, [5] * 4, rpm, [i] * 4
            )
            w.write_mavlink(m.pack(mav), m, 1_800_000_000_000_000_000 + i * 20_000_000)
    for speed in (0.0, 1000.0):
        stop = threading.Event()
        calls = itertools.count()
        summary = replay_log(
            path,
            MonitorConfig(),
            speed=speed,
            progress=lambda _f, calls=calls, stop=stop: next(calls) == 3 and stop.set(),
            stop=stop,
        )
        assert summary.problem == "interrupted: replayed up to the signal"
        assert 0 < summary.frames < 1000
        implausible = summary.frames // 2  # frames 1, 3, 5, ... of those replayed
        assert sum(summary.rejects.values()) == 4 * implausible, (speed, summary.frames)
