"""The current-only band's load term (issue 18): how well the averaged load foresaw the load
that followed, measured in the flight itself."""

from __future__ import annotations

import math

import pytest

from uav_energy.estimator.load_spread import (
    FLOOR_SHARE,
    HORIZON_S,
    PRIOR_REL_SIGMA,
    LoadSpread,
)
from uav_energy.estimator.stats import Ema


def _fly(load, seconds: float, tau_s: float = 50.0) -> LoadSpread:
    spread, ema, drawn = LoadSpread(), Ema(tau_s), 0.0
    dt = 0.1
    for k in range(int(seconds / dt)):
        t = k * dt
        i = load(t)
        ema.update(i, dt)
        drawn += i * dt
        spread.update(t + dt, ema.value, drawn)
    return spread


def test_before_enough_comparisons_the_prior_stands():
    s = _fly(lambda t: 10.0, HORIZON_S + 5.0)
    assert s.comparisons < 10 and s.rms() == PRIOR_REL_SIGMA


def test_a_steady_load_is_foreseen_exactly():
    s = _fly(lambda t: 10.0, 400.0)
    assert s.comparisons > 100 and s.rms() == pytest.approx(0.0, abs=1e-9)


def test_a_load_that_changes_on_the_horizons_scale_is_uncertain_by_about_its_swing():
    # cruise 12 A and hover 8 A, alternating every 60 s: the 50 s average misjudges the
    # next minute by a good part of the +-20% swing
    s = _fly(lambda t: 12.0 if int(t // 60) % 2 == 0 else 8.0, 900.0)
    assert 0.05 < s.rms() < 0.4


def test_a_longer_horizon_averages_more_but_keeps_a_floor():
    s = _fly(lambda t: 12.0 if int(t // 60) % 2 == 0 else 8.0, 900.0)
    r = s.rms()
    assert s.relative_sigma(None) == r and s.relative_sigma(HORIZON_S / 2) == r
    assert s.relative_sigma(4 * HORIZON_S) == pytest.approx(r / 2)
    assert s.relative_sigma(1e9) == pytest.approx(FLOOR_SHARE * r)
    assert s.relative_sigma(math.inf) == r  # no end in sight: no averaging claimed
