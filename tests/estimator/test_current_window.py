"""The current filter compares window means (issue 18): it learns on jittery rotor speeds, a
vehicle far from its profile starts from a coarse scale, and the windows are what the
reports and the rotors give."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.current_window import WindowAccumulator
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.model.load import discharge_current_a
from uav_energy.model.motor import current_ratios, with_current_ratios
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.samples import BatterySample, RotorSample

NS = 1_000_000_000


def _scaled(scale: float):
    m = PHANTOM2_E300.motor
    return replace(
        PHANTOM2_E300, motor=with_current_ratios(m, [r * scale for r in current_ratios(m)])
    )


def _fly(truth, seconds: float, jitter: float, seed: int = 1, rotor_hz=50, battery_hz=10):
    """A smooth flight (speeds wandering around 800 rad/s) whose ESC rpm jitters by
    +-``jitter`` sample to sample; the battery reports the true current at 10 Hz. Returns
    the monitor, and the model and true charge over each second."""
    rng = np.random.default_rng(seed)
    mon = EnergyMonitor(MonitorConfig())
    dt_r, dt_b = NS // rotor_hz, NS // battery_hz
    t, next_b = 0, 0
    per_s: list[tuple[float, float]] = []
    truth_as, model0, second = 0.0, 0.0, 1
    while t <= seconds * NS:
        ts = t / NS
        base = 800.0 + 60.0 * math.sin(ts / 7.0) + np.array([0.0, 15.0, -10.0, 5.0])
        true_i = float(discharge_current_a(truth, base))
        truth_as += true_i * dt_r / NS
        if t >= next_b:
            mon.update(BatterySample(t, 1, 0, 11.1, true_i, math.nan, math.nan, math.nan))
            next_b += dt_b
        seen = base * (1.0 + rng.uniform(-jitter, jitter, 4))
        mon.update(RotorSample(t, 1, 0, tuple(float(v) for v in seen)))
        if t >= second * NS:
            per_s.append((mon.consumed_model_as - model0, truth_as))
            model0, truth_as, second = mon.consumed_model_as, 0.0, second + 1
        t += dt_r
    return mon, per_s


@pytest.mark.parametrize("jitter", [0.0, 0.05])
def test_a_vehicle_at_a_third_of_its_profile_is_learnt_on_jittery_speeds(jitter):
    """True current 0.3x the profile's, ESC rpm at 50 Hz with +-5% jitter sample to sample,
    the battery at 10 Hz: after 10 s the model's charge per second is within 3% of the
    true one (the profile's was 3.3x), and the filter learnt from most reports."""
    mon, per_s = _fly(_scaled(0.3), 60.0, jitter)
    fit = mon.adaptation.current
    assert fit.scale != 1.0  # started from a coarse scale, said in the note
    assert "started at" in mon.adaptation.note()
    assert fit.updates > 300  # of ~600 reports
    for model_as, true_as in per_s[10:]:
        assert abs(model_as - true_as) < 0.03 * true_as, (model_as, true_as)


def test_a_vehicle_near_its_profile_starts_from_the_profile():
    mon, per_s = _fly(_scaled(1.15), 40.0, 0.05)
    fit = mon.adaptation.current
    assert fit.scale == 1.0 and "started at" not in mon.adaptation.note()
    for model_as, true_as in per_s[5:]:
        assert abs(model_as - true_as) < 0.03 * true_as, (model_as, true_as)


def test_a_sensor_that_reads_nothing_is_not_a_scale():
    """The measured current ~0 while the rotors turn: no coarse scale from it (a fiftieth
    of the model's at most), and the model is not taught that motors run on nothing."""
    dead = replace(PHANTOM2_E300)
    mon = EnergyMonitor(MonitorConfig())
    for k in range(400):
        t = k * NS // 50
        if k % 5 == 0:
            mon.update(BatterySample(t, 1, 0, 11.1, 0.01, math.nan, math.nan, math.nan))
        mon.update(RotorSample(t, 1, 0, (800.0, 810.0, 790.0, 805.0)))
    fit = mon.adaptation.current
    assert fit.scale == 1.0
    assert "not taken as a scale" in mon.adaptation.note()
    probe = (800.0,) * 4
    want = float(discharge_current_a(dead, np.array(probe)))
    got = fit.design(list(probe), [0.0] * 4, [True] * 4, None)[1]
    assert got > 0.5 * want


def test_a_window_is_the_trapezoid_of_the_reports_and_of_the_rotors_at_their_instants():
    acc = WindowAccumulator()
    on = [True] * 4
    out = []
    # rotors at 0, 0.2, 0.4 ... s; reports at 0.1, 0.35, 0.6, 0.85, 1.1 s (between samples)
    speeds = lambda t: [100.0 + 100.0 * t] * 4  # noqa: E731
    reports = [int(x * NS) for x in (0.1, 0.35, 0.6, 0.85, 1.1)]
    t_rot = 0
    for t_r in reports:
        while t_rot <= t_r:
            w = acc.rotor(t_rot, speeds(t_rot / NS), [0.0] * 4, on)
            out.append(w)
            last = t_rot
            t_rot += NS // 5
        w = acc.report(
            t_r, 10.0 * t_r / NS, False, 0.5, None, last, speeds(last / NS), [0.0] * 4, on
        )
        out.append(w)
    w = acc.rotor(t_rot, speeds(t_rot / NS), [0.0] * 4, on)
    windows = [x for x in [*out, w] if x is not None]
    assert len(windows) == 1
    win = windows[0]
    assert win.first.start_ns == reports[0] and win.end_ns == reports[-1]
    assert win.intervals == 4 and win.comm_a == 0.5
    # linear in time: the trapezoid is exact, the mean at the window's middle (0.6 s)
    assert win.measured_a == pytest.approx(6.0)
    n, sv, _, sa = win.regressors
    assert n == 4.0 and sv == pytest.approx(4 * 160.0)
    assert sa == 0.0
