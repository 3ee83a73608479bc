"""The trend and the outlier rule of a vehicle's history: the slope's stated uncertainty
holds the true slope as often as it says (also when the flights' own uncertainties are
too small: the Birge ratio widens it), gradual drift is no outlier, one flight off the
line is, and too little history is said, not judged."""

from __future__ import annotations

import numpy as np
import pytest

from uav_energy.fleet.trends import robust_outliers, weighted_trend

X = np.arange(10, dtype=float)


def _coverage(stated_sigma: float, true_sigma: float, trials: int = 400) -> float:
    """How often |fitted - true| <= 2 std over seeded vehicles (y = 20 + 0.5 x + noise)."""
    rng = np.random.default_rng(7)
    hits = 0
    for _ in range(trials):
        y = 20.0 + 0.5 * X + rng.normal(0.0, true_sigma, len(X))
        t = weighted_trend(X.tolist(), y.tolist(), [stated_sigma] * len(X))
        assert t.slope is not None and t.slope_std is not None
        hits += abs(t.slope - 0.5) <= 2.0 * t.slope_std
    return hits / trials


def test_the_slopes_uncertainty_holds_the_truth_at_its_stated_rate():
    assert 0.92 <= _coverage(0.3, 0.3) <= 0.99  # 2 sigma: 95.4%


def test_flights_that_scatter_more_than_they_say_widen_the_slopes_uncertainty():
    # the flights say 0.03 and scatter by 0.3: unwidened, 2 sigma would hold ~25%
    assert 0.85 <= _coverage(0.03, 0.3) <= 0.99


def test_a_flight_without_a_standard_error_makes_the_fit_unweighted():
    y = (20.0 + 0.5 * X + np.array([0.1, -0.1] * 5)).tolist()
    t = weighted_trend(X.tolist(), y, [0.1] * 9 + [None])
    assert t.slope == pytest.approx(np.polyfit(X, y, 1)[0], rel=1e-12)
    assert "unweighted" in t.note


def test_flights_without_a_figure_are_left_out_and_too_few_give_no_slope():
    t = weighted_trend([0.0, 1.0, 2.0, 3.0], [1.0, None, 3.0, None], [0.1] * 4)
    assert t.slope is None and t.flights == 2
    assert t.note == "no trend: 2 flights with a figure (needs >= 3)"
    same_day = weighted_trend([1.0, 1.0, 1.0], [1.0, 2.0, 3.0], [0.1] * 3)
    assert same_day.slope is None and "same x" in same_day.note


def test_a_steady_drift_is_no_outlier_but_a_flight_off_it_is():
    drift = (900.0 - 8.0 * X).tolist()  # a pack ageing: 9% over the history
    assert not any(robust_outliers(drift).flagged)
    off = list(drift)
    off[6] *= 1.10
    check = robust_outliers(off)
    assert [i for i, f in enumerate(check.flagged) if f] == [6]
    # one flight barely moves the median of the pairwise slopes: the others stay on it
    others = [abs(d) for i, d in enumerate(check.residual_sigma) if i != 6]
    assert max(others) < 1.0 < 4.0 < check.residual_sigma[6]


def test_the_sigma_has_a_floor_so_identical_flights_do_not_flag_their_noise():
    values = (1000.0 + np.array([0.0, 0.1, -0.1, 0.05, -0.05, 0.2])).tolist()
    values[2] += 2.0  # 0.2%: far off in MAD units, nothing at all for a motor
    check = robust_outliers(values)
    assert not any(check.flagged)
    assert check.sigma == pytest.approx(0.01 * 1000.0, rel=1e-3)
    assert "the floor 1% of the median" in check.note


def test_too_short_a_history_is_not_judged():
    check = robust_outliers([900.0, 901.0, None, 1200.0, 899.0])
    assert not any(check.flagged) and check.sigma is None
    assert check.note == "not judged: 4 flights with a figure (needs >= 5)"
