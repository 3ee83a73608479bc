"""A simulator log knows when its pack was empty: the remaining flight time is compared with
that truth, for the physics model and for the flight-stack estimate."""

from __future__ import annotations

import json
import math

from tests.cli_guard import main

from .conftest import ROOT

PAPER_LOG = ROOT / "replay_logs" / "paper_experiment.mcap"


def test_remaining_flight_time_is_compared_with_the_truth_of_a_simulator_log(tmp_path, capsys):
    rc = main(
        [
            "validate",
            str(PAPER_LOG),
            "--fit-fraction",
            "0.3",
            "--plot",
            str(tmp_path / "v.png"),
            "--profile-out",
            str(tmp_path / "held_out.toml"),
            "--json",
        ]
    )
    cap = capsys.readouterr()
    assert rc == 0
    v = json.loads(cap.out)
    rem = v["remaining"]
    assert rem is not None and "593.2 s" in v["remaining_note"]
    for who in ("model", "baseline"):
        assert all(math.isfinite(rem[who][k]) for k in ("mean_abs", "max_abs", "at_end"))
    # KiBaM knows the bound charge is not usable; remaining / 50 s average does not
    assert rem["model"]["mean_abs"] < rem["baseline"]["mean_abs"]
    assert v["consumed"]["model"]["mean_abs"] < v["consumed"]["baseline"]["mean_abs"]
    assert (tmp_path / "v.png").exists()
    # judged on the battery current by default: 37 battery samples in the 18 s fit window
    # are too few to calibrate, the monitor learns online there, and --profile-out says so
    assert v["truth"] == "battery" and v["calibration"] is None
    assert not (tmp_path / "held_out.toml").exists()
    assert "held_out.toml not written: the fit window could not be calibrated" in cap.err


def test_the_profile_calibrated_on_the_fit_window_is_written_with_profile_out(tmp_path, capsys):
    out = tmp_path / "held_out.toml"
    argv = ["validate", str(PAPER_LOG), "--fit-fraction", "0.3", "--truth", "esc"]
    rc = main([*argv, "--plot", str(tmp_path / "v.png"), "--profile-out", str(out), "--json"])
    v = json.loads(capsys.readouterr().out)
    assert rc == 0 and v["calibration"] is not None
    assert out.exists()


def test_a_log_whose_packs_hand_over_is_fitted_to_the_esc_currents_by_default(tmp_path, capsys):
    """The log's battery current is pack 0's: after the hand-over it is the charging pack's
    (-4 A), not what the vehicle draws, so the default is not the battery current there."""
    log = ROOT / "replay_logs" / "survey_drain.mcap"
    rc = main(["calibrate", str(log), "-o", str(tmp_path / "s.toml"), "--json"])
    report = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert report["truth"] == "esc" and not report["truth_requested"]
    assert "one pack's of 2" in report["truth_reason"] and "hand over" in report["truth_reason"]
