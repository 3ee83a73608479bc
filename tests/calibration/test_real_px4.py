"""The real PX4 log: what it supports, and the held-out accuracy next to the baseline."""

from __future__ import annotations

import json
import math

import pytest

from tests.cli_guard import main
from uav_energy.cli import build_parser
from uav_energy.commands.monitor_args import monitor_config
from uav_energy.model.params import load_profile

from .conftest import PX4_LOG, ROOT

pytestmark = pytest.mark.skipif(not PX4_LOG.exists(), reason="the shared real logs are not here")


def run(capsys, argv):
    rc = main(argv)
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    return cap.out


@pytest.fixture(scope="module")
def px4_profile(tmp_path_factory):
    out = tmp_path_factory.mktemp("px4") / "px4.toml"
    assert main(["calibrate", str(PX4_LOG), "-o", str(out)]) == 0
    return out


def test_the_report_names_the_esc_vs_battery_disagreement_with_its_figures(tmp_path, capsys):
    out = run(capsys, ["calibrate", str(PX4_LOG), "-o", str(tmp_path / "p.toml"), "--json"])
    report = json.loads(out)
    a = report["esc_battery_agreement"]
    assert a["disagree"]
    assert 25 < a["esc_sum_mean_a"] < 28 and 54 < a["battery_mean_a"] < 58
    assert 2.0 < a["ratio"] < 2.3
    assert "DISAGREE" in a["sentence"] and "--truth battery" in a["sentence"]
    assert report["truth"] == "esc"
    # the ESC voltage is the 6S supply, not the motor terminal voltage
    assert report["esc_voltage"]["kind"] == "supply"
    assert report["electrical_fit"]["source"] == "none"
    assert not report["motor"]["resistance_ohm"]["identified"]


def test_what_the_px4_log_identifies_and_what_it_cannot(tmp_path, capsys):
    report = json.loads(
        run(capsys, ["calibrate", str(PX4_LOG), "-o", str(tmp_path / "p.toml"), "--json"])
    )
    est = {e["name"]: e for e in report["current_fit"]["estimates"]}
    identified = {n for n, e in est.items() if e["identified"]}
    assert identified, "some terms are identifiable from 1330-2980 rpm"
    assert identified != set(est), "the narrow rpm range cannot identify all four terms"
    for e in est.values():
        if e["identified"]:
            assert e["std"] is not None and e["std"] < e["value"] / 3
        else:
            assert e["value"] == e["base"] and e["reason"]
    pack = report["pack"]
    r_int = pack["internal_resistance"]["estimates"][0]
    assert r_int["identified"] and 0.01 < r_int["value"] < 0.04
    assert "not identifiable" in pack["capacity_note"]
    assert "not identifiable: the log uses" in pack["kibam_note"]
    assert pack["pack_count"] == 1 and pack["nominal_voltage_v"] == pytest.approx(22.2)
    assert "BAT_CAPACITY = -1" in pack["capacity_source"]


def test_battery_truth_fits_the_battery_current_instead(tmp_path, capsys):
    report = json.loads(
        run(
            capsys,
            [
                "calibrate",
                str(PX4_LOG),
                "-o",
                str(tmp_path / "b.toml"),
                "--truth",
                "battery",
                "--json",
            ],
        )
    )
    assert report["truth"] == "battery"
    assert report["current_fit"]["samples_used"] > 50
    assert "fits the other" in report["esc_battery_agreement"]["sentence"]


def test_held_out_consumed_charge_error_is_printed_next_to_the_current_only_baseline(
    tmp_path, capsys
):
    plot = tmp_path / "validate.png"
    out = run(
        capsys,
        ["validate", str(PX4_LOG), "--fit-fraction", "0.3", "--plot", str(plot), "--json"],
    )
    v = json.loads(out)
    t0, t1 = v["fit_window_s"]
    assert t1 - t0 == pytest.approx(0.3 * (v["window_s"][1] - t0), rel=1e-6)
    for q in ("current", "consumed"):
        for who in ("model", "baseline"):
            figures = v[q][who]
            assert all(math.isfinite(figures[k]) for k in ("mean_abs", "max_abs", "at_end"))
    assert v["consumed"]["measured_end"] > 500  # As over the held-out 27 s
    assert v["remaining"] is None and "does not end empty" in v["remaining_note"]
    assert v["calibration"]["esc_battery_agreement"]["disagree"]
    assert plot.stat().st_size > 10_000
    text = run(capsys, ["validate", str(PX4_LOG), "--fit-fraction", "0.3", "--plot", str(plot)])
    assert "physics model" in text and "current-only baseline" in text
    assert "consumed charge over the validated part" in text
    assert "DISAGREE" in text


def test_a_calibrated_profile_loads_with_profile_in_sim_replay_and_live(px4_profile, capsys):
    vehicle = load_profile(px4_profile)
    assert vehicle.pack_count == 1
    p = str(px4_profile)
    run(
        capsys,
        [
            "sim",
            "--profile",
            p,
            "--duration",
            "2",
            "--speed",
            "0",
            "--connect",
            "udpout:127.0.0.1:9",
            "--quiet",
        ],
    )
    log = ROOT / "replay_logs" / "paper_experiment.mcap"
    out = run(capsys, ["replay", str(log), "--headless", "--profile", p, "--end", "5", "--json"])
    assert json.loads(out)["samples"] > 0
    args = build_parser().parse_args(["live", "--headless", "--profile", p])
    assert monitor_config(args).vehicle == vehicle
    # the profile loads in live; with no vehicle there, live says so and exits 1
    rc = main(
        [
            "live",
            "--headless",
            "--profile",
            p,
            "--duration",
            "0.2",
            "--connect",
            "udpin:127.0.0.1:14791",
            "--no-mission-download",
        ],
    )
    err = capsys.readouterr().err
    assert rc == 1 and "nothing arrived on udpin:127.0.0.1:14791" in err, err


def test_validate_with_a_given_profile_validates_the_whole_log(px4_profile, tmp_path, capsys):
    v = json.loads(
        run(
            capsys,
            [
                "validate",
                str(PX4_LOG),
                "--profile",
                str(px4_profile),
                "--plot",
                str(tmp_path / "v.png"),
                "--json",
            ],
        )
    )
    assert v["fit_window_s"] is None and v["calibration"] is None
    assert "in-sample" in v["consumed"]["baseline_name"]


def test_several_logs_of_one_vehicle_are_fitted_together(tmp_path, capsys):
    one = json.loads(
        run(capsys, ["calibrate", str(PX4_LOG), "-o", str(tmp_path / "1.toml"), "--json"])
    )
    two = json.loads(
        run(
            capsys,
            ["calibrate", str(PX4_LOG), str(PX4_LOG), "-o", str(tmp_path / "2.toml"), "--json"],
        )
    )
    assert two["rotor_data_s"] == pytest.approx(2 * one["rotor_data_s"])
    for a, b in zip(one["current_fit"]["estimates"], two["current_fit"]["estimates"], strict=True):
        assert a["identified"] == b["identified"]
        assert b["value"] == pytest.approx(a["value"], rel=1e-9)
        if a["identified"]:  # twice the samples: the uncertainty shrinks by sqrt(2)
            assert b["std"] == pytest.approx(a["std"] / 2**0.5, rel=0.02)
