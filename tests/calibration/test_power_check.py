"""calibrate notices a current that cannot be what the rotor speeds draw.

The logs are the simulator's (paper accounting: the battery current is the ESC sum) flown by
a motor with a tenth of Table I's friction and damping, so it draws ~17 A at hover (Table I's
~104 A would overflow MAVLink's int16 centiamperes at 327.67 A once scaled 5x), with the
battery current sensor mis-scaled as a wrong current-sensor scale makes it (Betaflight's 80
where 400 is usual reads 5x high). In the paper accounting the drive efficiency the check
computes is kappa_T v / V, 0.74 here: 5x reads 0.15 (< 0.3), 0.2x reads 3.7 (> 1).
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from tests.cli_guard import main
from uav_energy.profile_file import dumps_profile

from .conftest import BASE_MOTOR, TRUTH, record_sim_log

LIGHT = replace(
    TRUTH,
    name="sim-light-motor",
    motor=replace(
        TRUTH.motor,
        friction_torque_n_m=0.1 * BASE_MOTOR.friction_torque_n_m,
        viscous_damping_n_m_s_rad=0.1 * BASE_MOTOR.viscous_damping_n_m_s_rad,
    ),
)


@pytest.fixture(scope="module")
def light(tmp_path_factory):
    """(profile of the vehicle flown, {scale: log})."""
    folder = tmp_path_factory.mktemp("power_check")
    profile = folder / "light.toml"
    profile.write_text(dumps_profile(LIGHT), encoding="utf-8")
    logs = {
        k: record_sim_log(
            folder / f"scaled_{k}.mcap",
            LIGHT,
            duration_s=30.0,
            current_mode="paper",
            battery_current_scale=k,
        )
        for k in (1.0, 5.0, 0.2)
    }
    return profile, logs


def calibrate_json(capsys, log: Path, tmp_path: Path, *extra: str) -> dict:
    rc = main(["calibrate", str(log), "-o", str(tmp_path / "p.toml"), "--json", *extra])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    return json.loads(cap.out)


def test_a_battery_current_read_right_raises_no_warning(light, tmp_path, capsys):
    profile, logs = light
    report = calibrate_json(capsys, logs[1.0], tmp_path, "--profile", str(profile))
    assert report["truth"] == "battery"
    assert report["warnings"] == []
    check = report["power_check"]
    assert check["verdict"] == "ok" and check["plausible"] and check["current_scale"] is None
    assert 0.6 < check["efficiency"] < 0.9  # kappa_T v / V in the paper accounting: 0.74
    assert check["assumes_preset"] is None  # judged with the vehicle's own profile
    assert report["fitted_power_check"]["plausible"]
    assert all(c["ok"] for c in report["range_checks"])


@pytest.mark.parametrize(
    ("scale", "verdict", "bound"), [(5.0, "below floor", "at most"), (0.2, "above 1", "at least")]
)
def test_a_mis_scaled_battery_current_is_named_with_the_factor(
    light, scale, verdict, bound, tmp_path, capsys
):
    profile, logs = light
    report = calibrate_json(capsys, logs[scale], tmp_path, "--profile", str(profile))
    check = report["power_check"]
    assert check["verdict"] == verdict and not check["plausible"]
    # the factor that would make the current plausible points back towards the truth
    factor = check["current_scale"]
    assert factor < 1.0 if scale > 1 else factor > 1.0
    warning = [w for w in report["warnings"] if "cannot be what the rotor speeds draw" in w]
    assert len(warning) == 1 and "\n" not in warning[0]
    assert f"scaled by {bound} x" in warning[0]
    assert "sim-light-motor" in warning[0] and "preset" not in warning[0]
    # the text output says the same in one line
    rc = main(
        ["calibrate", str(logs[scale]), "-o", str(tmp_path / "t.toml"), "--profile", str(profile)]
    )
    out = capsys.readouterr().out
    assert rc == 0
    lines = [line for line in out.splitlines() if "cannot be what the rotor speeds draw" in line]
    assert len(lines) == 1 and lines[0].startswith("WARNING: ")


def test_five_times_the_current_also_makes_the_fitted_avionics_current_implausible(
    light, tmp_path, capsys
):
    profile, logs = light
    report = calibrate_json(capsys, logs[5.0], tmp_path, "--profile", str(profile))
    share = {c["name"]: c for c in report["range_checks"]}["avionics_share"]
    assert not share["ok"] and share["value"] > 0.7  # the gap is 4x the ESC sum
    assert share["message"] in report["warnings"]


def test_with_the_built_in_preset_the_check_says_it_assumes_the_preset_propeller(
    light, tmp_path, capsys
):
    """The vehicle is not the preset: the preset's rotors demand far more power at these
    speeds than this vehicle draws, so even a right current fails the check, and the line
    says that the profile may be what is wrong."""
    _, logs = light
    report = calibrate_json(capsys, logs[1.0], tmp_path)
    check = report["power_check"]
    assert check["assumes_preset"] == "phantom2-e300" and check["verdict"] == "above 1"
    (line,) = [w for w in report["warnings"] if "cannot be what the rotor speeds draw" in w]
    assert "assumes the built-in phantom2-e300 preset's propeller and motor" in line
    assert "the preset is not this vehicle OR the current sensor is mis-scaled" in line


def test_the_esc_currents_are_checked_the_same_way_with_truth_esc(light, tmp_path, capsys):
    profile, logs = light
    report = calibrate_json(
        capsys, logs[5.0], tmp_path, "--profile", str(profile), "--truth", "esc"
    )
    assert report["truth"] == "esc" and report["power_check"]["truth"] == "esc"
    assert report["power_check"]["plausible"]  # the ESCs report their own currents right
