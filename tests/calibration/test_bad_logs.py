"""Logs that cannot be calibrated get one clear line and exit code 2, never a fit of noise."""

from __future__ import annotations

import pytest

from tests.cli_guard import main

from .conftest import DATAFLASH_LOG, PX4_LOG, hover_rpm, varying_rpm, write_synthetic_log


def refused(capsys, argv) -> str:
    rc = main(argv)
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1 and err.startswith("uav-energy: error: ")
    assert "Traceback" not in err
    return err


@pytest.mark.skipif(not DATAFLASH_LOG.exists(), reason="the shared real logs are not here")
def test_the_dataflash_log_has_no_rotor_speed_to_calibrate(tmp_path, capsys):
    """(validate runs on it, on the motor-commands rung: tests/calibration/test_validate_rungs.py)"""
    err = refused(capsys, ["calibrate", str(DATAFLASH_LOG), "-o", str(tmp_path / "p.toml")])
    assert "no rotor speed in this log" in err
    assert not (tmp_path / "p.toml").exists()


@pytest.mark.skipif(not PX4_LOG.exists(), reason="the shared real logs are not here")
def test_a_cut_of_the_px4_log_is_too_short(tmp_path, capsys):
    data = PX4_LOG.read_bytes()
    cut = tmp_path / "cut.ulg"
    cut.write_bytes(data[: int(0.15 * len(data))])
    err = refused(capsys, ["calibrate", str(cut), "-o", str(tmp_path / "p.toml")])
    assert "too short to calibrate" in err and "needs >= 10 s and >= 50 samples" in err


@pytest.mark.skipif(not PX4_LOG.exists(), reason="the shared real logs are not here")
def test_a_fit_window_with_too_few_battery_samples_is_too_short_to_calibrate(capsys):
    """validate, judged on the battery current, says so and lets the monitor learn online in
    the fit window instead (what the monitor learns is the battery current)."""
    rc = main(["validate", str(PX4_LOG), "--fit-fraction", "0.3", "--truth", "battery"])
    out = capsys.readouterr().out
    assert rc == 0
    assert "too short to calibrate with --truth battery" in out
    assert "learnt online on" in out


def test_a_constant_speed_log_has_nothing_to_fit(tmp_path, capsys):
    log = write_synthetic_log(
        tmp_path / "hover.mcap", 30.0, 10.0, rpm=hover_rpm, esc_current_a=24.0, battery=True
    )
    err = refused(capsys, ["calibrate", str(log), "-o", str(tmp_path / "p.toml")])
    assert "rotor speed is constant" in err


def test_a_log_without_electrical_data_is_refused(tmp_path, capsys):
    log = write_synthetic_log(
        tmp_path / "rpm_only.mcap",
        30.0,
        10.0,
        rpm=varying_rpm,
        esc_current_a=None,
        battery=False,
        rpm_message="RPM",
    )
    err = refused(capsys, ["calibrate", str(log), "-o", str(tmp_path / "p.toml")])
    assert "no electrical data in this log" in err


def test_asking_for_esc_truth_without_esc_current_says_so(tmp_path, capsys):
    log = write_synthetic_log(
        tmp_path / "no_esc_current.mcap",
        30.0,
        10.0,
        rpm=varying_rpm,
        esc_current_a=None,
        battery=True,
    )
    err = refused(capsys, ["calibrate", str(log), "-o", str(tmp_path / "p.toml"), "--truth", "esc"])
    assert "--truth esc, but the log has no ESC current" in err


def test_a_fit_fraction_outside_zero_one_is_refused(tmp_path, capsys):
    log = write_synthetic_log(
        tmp_path / "v.mcap", 30.0, 10.0, rpm=varying_rpm, esc_current_a=24.0, battery=True
    )
    err = refused(capsys, ["validate", str(log), "--fit-fraction", "1.5"])
    assert "--fit-fraction" in err


def test_without_esc_current_the_avionics_current_is_the_gap_to_what_the_motors_draw(
    tmp_path, capsys
):
    """No ESC current to split the battery's: with the same four rotors spinning throughout
    T_f/kappa_T and the avionics current are one column, so T_f/kappa_T keeps the base's and
    the avionics current is the gap to what the motors draw (here none is identifiable: the
    log's constant 90 A is what the fitted motors draw, and it stays at the base's 0)."""
    import json

    log = write_synthetic_log(
        tmp_path / "battery_only.mcap",
        30.0,
        10.0,
        rpm=varying_rpm,
        esc_current_a=None,
        battery=True,
    )
    rc = main(["calibrate", str(log), "-o", str(tmp_path / "p.toml"), "--json"])
    report = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert report["truth"] == "battery" and "judged on it" in report["truth_reason"]
    offset = report["load_offset"]
    assert offset["source"] == "battery fit" and "gap to what the motors draw" in offset["note"]
    assert not offset["estimate"]["identified"] and offset["avionics_current_a"] == 0.0
    est = {e["name"]: e for e in report["current_fit"]["estimates"]}
    assert not est["friction_torque_n_m"]["identified"]
    assert "collinear with the avionics current" in est["friction_torque_n_m"]["reason"]
