"""Calibration recovers the known motor of a simulator flight from its MCAP log.

The log is what a user would have: ESC_TELEMETRY_1_TO_4 at 50 Hz (rpm in whole rpm,
current in cA, the pack voltage in cV) and BATTERY_STATUS at 2 Hz (mV, cA, mAh), flown by a
motor whose R, T_f, kappa_0 and D_f differ by 15-20% from Table I, in the power-balance
current mode (so the battery current carries R and kappa_E), with a 0.3 s motor lag and
gusts so that speed and dv/dt vary.

Tolerance 2%: the wire quantisation alone (0.01 A in ~25 A, 1 rpm = 0.1 rad/s) moves the
estimates by less than 0.1%; what remains is timing: the simulator evaluates the current at
the middle of its last 2 ms physics step while the ESC message carries the speed at its
end, and dv/dt comes from a parabola through neighbouring 20 ms samples. Measured errors
are <= 0.8% (R -0.75%, kappa_0 +0.6%, kappa_E +0.5%, J -0.3%, T_f +0.2%, D_f -0.1%).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.cli_guard import main
from uav_energy.calibration.fit_motor import current_specs
from uav_energy.calibration.lsq import fit_linear
from uav_energy.logfile.reader import LogReader
from uav_energy.profile_file import load_profile

from .conftest import MOTOR_LAG_S, PHANTOM2_E300, TRUTH

FIELDS = (
    "resistance_ohm",
    "back_emf_constant_v_s_rad",
    "friction_torque_n_m",
    "drag_coefficient_n_m_s2_rad2",
    "viscous_damping_n_m_s_rad",
    "rotor_inertia_kg_m2",
)


def run_json(capsys, argv):
    rc = main(argv)
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    return json.loads(captured.out)


def test_the_fitter_recovers_the_motor_exactly_from_the_truth_topic(sim_log):
    """Unit test of the fit itself: the truth topic's currents against the speed at which
    the simulator evaluated them (v = command - tau dv/dt, at the sub-step midpoint)."""
    with LogReader(sim_log) as r:
        rows = [d for _, _, d in r.json_messages(topics=["/truth/state"])]
    cmd = np.array([d["rotor_commands_rad_s"] for d in rows]).ravel()
    a = np.array([d["rotor_accels_rad_s2"] for d in rows]).ravel()
    i = np.array([d["rotor_currents_a"] for d in rows]).ravel()
    powered = cmd > 0
    v = (cmd - MOTOR_LAG_S * a)[powered]
    a, i = a[powered], i[powered]
    x = np.column_stack([np.ones_like(v), v, v * v, a])
    fit = fit_linear(x, i, current_specs(PHANTOM2_E300.motor))
    kT = PHANTOM2_E300.motor.torque_constant_n_m_a
    for e in fit.estimates:
        assert e.identified
        assert e.value * kT == pytest.approx(getattr(TRUTH.motor, e.name), rel=1e-6)


def test_calibration_through_the_mcap_recovers_the_changed_parameters_within_2_percent(
    sim_log, tmp_path, capsys
):
    profile = tmp_path / "sim.toml"
    report = run_json(
        capsys, ["calibrate", str(sim_log), "-o", str(profile), "--json", "--truth", "esc"]
    )
    assert report["truth"] == "esc"
    assert report["electrical_fit"]["source"] == "power balance"
    fitted = load_profile(profile)
    for name in FIELDS:
        assert report["motor"][name]["identified"], name
        assert getattr(fitted.motor, name) == pytest.approx(getattr(TRUTH.motor, name), rel=0.02), (
            name
        )
    # kappa_T is never identifiable from electrical data: kept at the base
    assert fitted.motor.torque_constant_n_m_a == PHANTOM2_E300.motor.torque_constant_n_m_a
    assert not report["motor"]["torque_constant_n_m_a"]["identified"]
    # the pack: the simulator's pack voltage has no sag; two packs in the log
    assert not report["pack"]["internal_resistance"] or not any(
        e["identified"] for e in report["pack"]["internal_resistance"]["estimates"]
    )
    assert fitted.pack_count == 2
    assert fitted.battery.nominal_voltage_v == pytest.approx(11.1)
    assert (tmp_path / "sim_fit.png").stat().st_size > 10_000


def test_in_the_papers_accounting_the_battery_current_says_nothing_about_r(tmp_path, capsys):
    """Same flight, paper current mode: i_bat = sum i_r, so R and kappa_E are reported
    as not identifiable and keep the base values; the current terms are still recovered
    from the ESC currents (50 Hz; the battery's 2 Hz cannot pin them to 2%), and the
    default battery fit finds no avionics current (the gap to the ESC sum is 0)."""
    from .conftest import record_sim_log

    log = record_sim_log(tmp_path / "paper_mode.mcap", TRUTH, duration_s=30.0, current_mode="paper")
    default = run_json(capsys, ["calibrate", str(log), "-o", str(tmp_path / "d.toml"), "--json"])
    assert default["truth"] == "battery" and default["warnings"] == []
    offset = default["load_offset"]["estimate"]
    assert not offset["identified"] and offset["value"] == 0.0
    profile = tmp_path / "paper.toml"
    report = run_json(
        capsys, ["calibrate", str(log), "-o", str(profile), "--json", "--truth", "esc"]
    )
    assert report["electrical_fit"]["source"] == "none"
    assert "paper's accounting" in report["electrical_fit"]["note"]
    fitted = load_profile(profile)
    assert fitted.motor.resistance_ohm == PHANTOM2_E300.motor.resistance_ohm
    for name in FIELDS[2:]:
        assert getattr(fitted.motor, name) == pytest.approx(getattr(TRUTH.motor, name), rel=0.02), (
            name
        )


def test_the_text_report_lists_each_parameter_with_its_uncertainty(sim_log, tmp_path, capsys):
    rc = main(
        [
            "calibrate",
            str(sim_log),
            "-o",
            str(tmp_path / "p.toml"),
            "--plot",
            str(tmp_path / "f.png"),
            "--truth",
            "esc",
        ]
    )
    out = capsys.readouterr().out
    assert rc == 0
    assert "T_f/kappa_T      = " in out and "+-" in out
    assert "R^2" in out and "residual RMS" in out
    assert "kappa_T kept at the base profile's" in out
    assert "KiBaM omega and k_F: not identifiable: the log uses" in out
    assert (tmp_path / "f.png").exists()
