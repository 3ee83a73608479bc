"""The bounded least squares says what the data identifies, with honest uncertainties."""

from __future__ import annotations

import numpy as np
import pytest

from uav_energy.calibration.lsq import ParamSpec, fit_linear

SPECS = (
    ParamSpec("a", "a", "A", base=1.0),
    ParamSpec("b", "b", "A.s/rad", base=0.01),
    ParamSpec("c", "c", "A.s^2/rad^2", base=1e-5),
)


def design(v):
    return np.column_stack([np.ones_like(v), v, v * v])


def test_exact_data_recovers_every_parameter_with_tiny_uncertainty():
    v = np.linspace(200.0, 1000.0, 400)
    y = design(v) @ np.array([2.0, 0.02, 3e-6])
    fit = fit_linear(design(v), y + 1e-9 * np.sin(v), SPECS)
    assert all(e.identified for e in fit.estimates)
    np.testing.assert_allclose([e.value for e in fit.estimates], [2.0, 0.02, 3e-6], rtol=1e-6)
    assert fit.r_squared == pytest.approx(1.0, abs=1e-12)


def test_reported_uncertainty_matches_the_scatter_of_repeated_fits():
    rng = np.random.default_rng(1)
    v = np.linspace(200.0, 1000.0, 300)
    x = design(v)
    truth = np.array([2.0, 0.02, 3e-6])
    values, stds = [], []
    for _ in range(200):
        fit = fit_linear(x, x @ truth + rng.normal(0, 0.1, len(v)), SPECS, clip_sigma=None)
        values.append([e.value for e in fit.estimates])
        stds.append([e.std for e in fit.estimates])
    scatter = np.std(values, axis=0)
    np.testing.assert_allclose(np.mean(stds, axis=0), scatter, rtol=0.15)
    np.testing.assert_allclose(np.mean(values, axis=0), truth, rtol=0.05)


def test_a_narrow_range_leaves_collinear_terms_at_their_base_value_with_the_reason():
    rng = np.random.default_rng(2)
    v = np.linspace(240.0, 260.0, 200)  # 1, v and v^2 are nearly the same column here
    y = design(v) @ np.array([2.0, 0.02, 3e-6]) + rng.normal(0, 0.05, len(v))
    fit = fit_linear(design(v), y, SPECS)
    fixed = [e for e in fit.estimates if not e.identified]
    assert fixed, "a 20 rad/s range cannot identify three terms"
    for e in fixed:
        assert e.value == e.base and e.std is None and e.reason
    assert fit.condition_number > 1e3
    assert abs(fit.strongest_correlation[2]) > 0.99


def test_a_coefficient_the_data_pull_below_zero_is_held_at_the_base_not_at_a_negative():
    v = np.linspace(200.0, 1000.0, 300)
    y = design(v) @ np.array([-0.5, 0.02, 3e-6])  # a negative intercept is unphysical
    fit = fit_linear(design(v), y, SPECS)
    a = fit.by_name("a")
    assert not a.identified and a.value == 1.0 and "bound" in a.reason


def test_outliers_are_left_out_and_counted():
    rng = np.random.default_rng(3)
    v = np.linspace(200.0, 1000.0, 500)
    y = design(v) @ np.array([2.0, 0.02, 3e-6]) + rng.normal(0, 0.01, len(v))
    y[::50] += 5.0
    fit = fit_linear(design(v), y, SPECS)
    assert fit.outliers == 10
    np.testing.assert_allclose([e.value for e in fit.estimates], [2.0, 0.02, 3e-6], rtol=2e-2)
