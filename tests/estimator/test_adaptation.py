"""The monitor learns the vehicle: the current filter, the pack filter, and what they give."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from uav_energy.estimator.current_fit import CurrentFit
from uav_energy.estimator.pack_fit import PackFit
from uav_energy.model.load import discharge_current_a
from uav_energy.model.motor import current_ratios
from uav_energy.model.params import PHANTOM2_E300, AvionicsParams

NS = 1_000_000_000


def _true_vehicle():
    m = PHANTOM2_E300.motor
    motor = replace(
        m,
        friction_torque_n_m=m.friction_torque_n_m * 1.15,
        drag_coefficient_n_m_s2_rad2=m.drag_coefficient_n_m_s2_rad2 * 0.85,
        viscous_damping_n_m_s_rad=m.viscous_damping_n_m_s_rad * 1.1,
    )
    return replace(PHANTOM2_E300, motor=motor, avionics=AvionicsParams(current_a=3.0))


def _feed(fit, truth, speeds_list, t0=0):
    for k, speeds in enumerate(speeds_list):
        measured = float(discharge_current_a(truth, np.array(speeds)))
        h, model = fit.design(list(speeds), [0.0] * 4, [v > 0 for v in speeds], None)
        fit.update(t0 + (k + 1) * NS // 10, measured, h, model)


def _model(fit, speeds):
    return fit.design(list(speeds), [0.0] * 4, [True] * 4, None)[1]


def test_the_current_filter_learns_a_vehicle_that_is_not_its_profile():
    truth = _true_vehicle()
    fit = CurrentFit(PHANTOM2_E300)
    rng = np.random.default_rng(3)
    speeds = [tuple(rng.uniform(600, 1000, 4)) for _ in range(400)]
    _feed(fit, truth, speeds)
    for probe in ((700.0,) * 4, (950.0, 900.0, 850.0, 1000.0)):
        want = float(discharge_current_a(truth, np.array(probe)))
        before = float(discharge_current_a(PHANTOM2_E300, np.array(probe)))
        assert abs(_model(fit, probe) - want) < 0.01 * want
        assert abs(before - want) > 0.03 * want  # the profile alone was off


def test_steady_hover_moves_only_the_sum_it_reveals():
    """One operating point identifies one combination: the measured current is matched
    there, and no ratio runs away from the profile (nothing drifts in steady flight)."""
    truth = replace(PHANTOM2_E300, avionics=AvionicsParams(current_a=4.0))
    fit = CurrentFit(PHANTOM2_E300)
    _feed(fit, truth, [(900.0,) * 4] * 3000)
    hover = (900.0,) * 4
    want = float(discharge_current_a(truth, np.array(hover)))
    assert abs(_model(fit, hover) - want) < 0.05
    prior = np.array([*current_ratios(PHANTOM2_E300.motor), 0.0])
    sigma0 = np.sqrt(np.diag(CurrentFit(PHANTOM2_E300).P))
    moved = np.abs(fit.x - prior) / sigma0
    assert np.all(moved < 1.0), moved  # each within one prior sigma
    # and the uncertainty of the unexcited directions was not collapsed
    assert fit.state().sigmas[2] > 0.3 * sigma0[2]


def test_sentinels_outliers_and_a_frozen_sensor_are_left_out():
    truth = _true_vehicle()
    fit = CurrentFit(PHANTOM2_E300)
    rng = np.random.default_rng(5)
    _feed(fit, truth, [tuple(rng.uniform(600, 1000, 4)) for _ in range(100)])
    x = fit.x.copy()
    h, model = fit.design([800.0] * 4, [0.0] * 4, [True] * 4, None)
    assert not fit.update(200 * NS, 65535.0, h, model)  # a sentinel
    assert not fit.update(201 * NS, math.nan, h, model)
    assert not fit.update(202 * NS, model + 80.0, h, model)  # one spike
    assert fit.outliers == 1
    np.testing.assert_allclose(fit.x, x)
    # a frozen sensor: the same value while the load moves by 20 A
    for k in range(10):
        speeds = [700.0 + 30 * k] * 4
        h, model = fit.design(speeds, [0.0] * 4, [True] * 4, None)
        fit.update((300 + k) * NS, 77.0, h, model, sum(speeds))
    assert fit.stale >= 3


def test_a_run_of_outliers_is_a_new_regime_the_filter_follows():
    """A payload switched on (+8 A for good): after a few outliers the filter takes it."""
    truth = _true_vehicle()
    fit = CurrentFit(PHANTOM2_E300)
    rng = np.random.default_rng(7)
    speeds = [tuple(rng.uniform(600, 1000, 4)) for _ in range(600)]
    _feed(fit, truth, speeds[:300])
    heavier = replace(truth, avionics=AvionicsParams(current_a=11.0))
    _feed(fit, heavier, speeds[300:], t0=100 * NS)
    probe = (800.0,) * 4
    want = float(discharge_current_a(heavier, np.array(probe)))
    assert abs(_model(fit, probe) - want) < 0.01 * want


def _drain(fit, drawable, fill0, q0, pack=0, upto=0.5, step=36.0):
    q = q0
    while True:
        fill = math.floor(100 * (fill0 - (q - q0) / drawable)) / 100  # truncating FC
        fit.observe(pack, fill, q)
        if (q - q0) / drawable > upto:
            return q
        q += step


def test_the_pack_filter_learns_the_drawable_charge_from_remaining_steps():
    b = PHANTOM2_E300.battery
    true_drawable = 1.12 * b.splitting_factor * b.capacity_as
    fit = PackFit(b, 2)
    assert fit.drawable_as == b.splitting_factor * b.capacity_as
    _drain(fit, true_drawable, 0.83, q0=1500.0)  # counting since boot, not from full
    assert abs(fit.drawable_as - true_drawable) < 0.01 * true_drawable
    y1, sigma = fit.available_as(0)
    true_y1 = (0.83 - 0.5) * true_drawable
    assert abs(y1 - true_y1) < 0.012 * true_drawable
    assert sigma > 0


def test_a_counter_reset_starts_the_pack_again_instead_of_bending_the_fit():
    b = PHANTOM2_E300.battery
    true_drawable = 0.9 * b.splitting_factor * b.capacity_as
    fit = PackFit(b, 1)
    _drain(fit, true_drawable, 1.0, q0=0.0, upto=0.3)
    learnt = fit.drawable_as
    fit.observe(0, 0.95, 0.0)  # a fresh pack, its counter from 0
    assert fit.resets == 1
    assert abs(fit.drawable_as - learnt) < 1e-9 * learnt
    y1, _ = fit.available_as(0)
    assert abs(y1 - 0.95 * learnt) < 0.01 * learnt


def test_profile_out_writes_the_learnt_vehicle_that_sim_and_replay_load(tmp_path):
    """replay --profile-out: a profile of what was learnt; it loads as a --profile, and the
    sim flies it."""
    from tests.cli_guard import main
    from uav_energy.profile_file import load_profile

    root = Path(__file__).resolve().parents[2]
    log = root / "replay_logs" / "survey_drain.mcap"
    out = tmp_path / "learnt.toml"
    assert main(["replay", str(log), "--headless", "--end", "120", "--profile-out", str(out)]) == 0
    learnt = load_profile(out)
    assert learnt.name.endswith("-learnt")
    assert learnt.avionics.current_a >= 0.0
    drawable = learnt.battery.splitting_factor * learnt.battery.capacity_as
    assert abs(drawable - 28800.0) < 0.03 * 28800.0  # the matched vehicle's pack
    sim = ["sim", "--profile", str(out), "--speed", "0", "--duration", "5", "--quiet"]
    assert main(sim) == 0


def test_profile_out_onto_the_log_itself_is_refused(tmp_path):
    from tests.cli_guard import main

    root = Path(__file__).resolve().parents[2]
    log = tmp_path / "x.mcap"
    log.write_bytes((root / "replay_logs" / "paper_experiment.mcap").read_bytes())
    before = log.read_bytes()
    assert main(["replay", str(log), "--headless", "--profile-out", str(log)]) == 2
    assert log.read_bytes() == before


def test_a_dead_current_sensor_is_not_a_new_regime_and_nothing_crashes():
    """A sensor that dies and reads ~0 A while the rotors turn: outliers, never followed
    (following it had driven the friction to 0, which the motor model refuses)."""
    truth = _true_vehicle()
    fit = CurrentFit(PHANTOM2_E300)
    rng = np.random.default_rng(11)
    speeds = [tuple(rng.uniform(600, 1000, 4)) for _ in range(400)]
    _feed(fit, truth, speeds[:200])
    learnt = fit.x.copy()
    for k, sp in enumerate(speeds[200:]):
        h, model = fit.design(list(sp), [0.0] * 4, [True] * 4, None)
        fit.update((100 + k) * NS, 0.05, h, model, sum(sp))
    assert fit.outliers + fit.stale >= 190  # each either an outlier or a frozen reading
    np.testing.assert_allclose(fit.x, learnt, rtol=1e-6)
    fit.vehicle()  # a valid vehicle


def test_a_first_report_far_from_the_model_is_gated_too():
    fit = CurrentFit(PHANTOM2_E300)
    h, model = fit.design([900.0] * 4, [0.0] * 4, [True] * 4, None)
    assert not fit.update(NS, 900.0, h, model, 3600.0)
    assert fit.outliers == 1
