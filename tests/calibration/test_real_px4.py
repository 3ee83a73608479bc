"""The real PX4 log: what it supports, and the held-out accuracy next to the baseline."""

from __future__ import annotations

import json
import math

import pytest

from tests.cli_guard import main
from uav_energy.cli import build_parser
from uav_energy.commands.monitor_args import monitor_config
from uav_energy.profile_file import load_profile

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
    assert "DISAGREE" in a["sentence"] and "--truth esc fits the ESC currents" in a["sentence"]
    # the default is the battery current: the monitor is judged on it
    assert report["truth"] == "battery" and not report["truth_requested"]
    assert "judged on it" in report["truth_reason"]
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


def test_the_default_fits_the_battery_current_with_the_gap_to_the_esc_sum_as_avionics_current(
    tmp_path, capsys
):
    profile = tmp_path / "b.toml"
    report = json.loads(run(capsys, ["calibrate", str(PX4_LOG), "-o", str(profile), "--json"]))
    assert report["truth"] == "battery"
    assert report["current_fit"]["samples_used"] > 50
    offset = report["load_offset"]
    assert offset["source"] == "gap to the ESC sum"
    e = offset["estimate"]
    assert e["identified"] and 28 < e["value"] < 31 and 0 < e["std"] < 1  # battery - ESC sum
    assert load_profile(profile).avionics.current_a == pytest.approx(e["value"])
    text = run(capsys, ["calibrate", str(PX4_LOG), "-o", str(tmp_path / "t.toml")])
    assert "I_avionics       = " in text and "avionics current_a, from the gap" in text


def test_truth_esc_fits_the_motors_alone(tmp_path, capsys):
    profile = tmp_path / "e.toml"
    report = json.loads(
        run(capsys, ["calibrate", str(PX4_LOG), "-o", str(profile), "--truth", "esc", "--json"])
    )
    assert report["truth"] == "esc" and report["truth_requested"]
    assert report["load_offset"]["estimate"] is None
    assert load_profile(profile).avionics.current_a == 0.0  # the base's
    assert "--truth battery fits the battery current" in report["esc_battery_agreement"]["sentence"]


def test_the_default_profile_replays_the_measured_charge_where_the_esc_fit_does_not(
    tmp_path, capsys
):
    """Issue 18's acceptance figure: replay with --adapt off, charge model - measured.
    Measured: -17.7 As of 2218 As with the default (battery) fit, -1198 As with --truth esc."""
    errors = {}
    for truth in ("default", "esc"):
        profile = tmp_path / f"{truth}.toml"
        extra = [] if truth == "default" else ["--truth", truth]
        run(capsys, ["calibrate", str(PX4_LOG), "-o", str(profile), *extra])
        summary = json.loads(
            run(
                capsys,
                [
                    "replay",
                    str(PX4_LOG),
                    "--headless",
                    "--profile",
                    str(profile),
                    "--adapt",
                    "off",
                    "--json",
                ],
            )
        )
        errors[truth] = summary["consumed_error_as"]
    assert abs(errors["default"]) < 60
    assert errors["esc"] < -1000


def test_the_power_check_says_the_px4_current_does_not_fit_the_preset_propeller(tmp_path, capsys):
    """1.2 kW at 1330-2980 rpm: the preset's 9.4" rotors would absorb 89 W there (drive
    efficiency 0.07). The line must say it assumes the preset: the PX4 vehicle is a 6S
    quad with larger propellers, not a mis-scaled sensor as far as this log can tell."""
    report = json.loads(
        run(capsys, ["calibrate", str(PX4_LOG), "-o", str(tmp_path / "p.toml"), "--json"])
    )
    check = report["power_check"]
    assert check["verdict"] == "below floor" and check["assumes_preset"] == "phantom2-e300"
    assert 0.05 < check["efficiency"] < 0.1 and check["current_scale"] < 0.3
    warnings = report["warnings"]
    assert any("assumes the built-in phantom2-e300 preset" in w for w in warnings)
    # the fitted model: kappa_T kept at kV 920 rpm/V, an avionics current of half the pack's
    assert not report["fitted_power_check"]["plausible"]
    assert any("rpm/V would make them plausible" in w for w in warnings)
    assert any("avionics current" in w and "53%" in w for w in warnings)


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
    # judged on the battery current by default; its 30% holds too few battery samples to
    # calibrate, so the monitor learns online in the fit window
    assert v["truth"] == "battery" and v["calibration"] is None
    assert any("too short to calibrate with --truth battery" in n for n in v["notes"])
    assert plot.stat().st_size > 10_000
    text = run(
        capsys,
        ["validate", str(PX4_LOG), "--fit-fraction", "0.3", "--plot", str(plot), "--truth", "esc"],
    )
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
    # (a copy: the same file twice is refused, the same flight in two files is two logs)
    copy = tmp_path / "again.ulg"
    copy.write_bytes(PX4_LOG.read_bytes())
    two = json.loads(
        run(
            capsys,
            ["calibrate", str(PX4_LOG), str(copy), "-o", str(tmp_path / "2.toml"), "--json"],
        )
    )
    assert two["rotor_data_s"] == pytest.approx(2 * one["rotor_data_s"])
    for a, b in zip(one["current_fit"]["estimates"], two["current_fit"]["estimates"], strict=True):
        assert a["identified"] == b["identified"]
        assert b["value"] == pytest.approx(a["value"], rel=1e-9)
        if a["identified"]:  # twice the samples: the uncertainty shrinks by sqrt(2)
            assert b["std"] == pytest.approx(a["std"] / 2**0.5, rel=0.02)


def test_a_profile_calibrate_judged_not_physical_says_so_where_it_is_used(tmp_path):
    """(a hostile run: calibrate wrote such a profile with exit 0 and nothing in it, so a
    later --profile trusted it fully)"""
    from tests.cli_guard import run_cli

    out = tmp_path / "p.toml"
    r = run_cli(["calibrate", PX4_LOG, "-o", out])
    assert r.code == 0 and "calibrate judged the fit not physical" in r.stderr
    warned = [ln for ln in out.read_text().splitlines() if ln.startswith("# calibrate warned:")]
    assert warned and all("WARNING" in ln for ln in warned)
    r2 = run_cli(["replay", PX4_LOG, "--headless", "--profile", out])
    assert r2.code == 0 and "calibrate judged it not physical" in r2.stderr
