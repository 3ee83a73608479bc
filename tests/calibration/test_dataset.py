"""Aligned time series from a log, and the smoothed rotor acceleration."""

from __future__ import annotations

import numpy as np
import pytest

from uav_energy.calibration.dataset import load_flight, smoothed_derivative

from .conftest import PX4_LOG


def test_smoothed_derivative_is_exact_for_a_parabola_on_an_irregular_grid():
    rng = np.random.default_rng(0)
    t = np.cumsum(rng.uniform(0.2, 0.7, 60))
    y = 3.0 + 2.0 * t - 0.5 * t * t
    a = smoothed_derivative(t, np.column_stack([y, np.where(t > 5, y, np.nan)]))
    np.testing.assert_allclose(a[:, 0], 2.0 - t, atol=1e-9)
    late = t > 6
    np.testing.assert_allclose(a[late, 1], (2.0 - t)[late], atol=1e-9)
    assert np.all(np.isnan(a[t <= 5, 1]))


@pytest.mark.skipif(not PX4_LOG.exists(), reason="the shared real logs are not here")
def test_the_px4_log_gives_esc_and_battery_series_in_si():
    f = load_flight(PX4_LOG)
    r = f.rotors
    assert len(r) == 127 and r.speeds_rad_s.shape == (127, 4)
    rpm = r.speeds_rad_s * 60 / (2 * np.pi)
    assert 1300 < np.nanmin(rpm) < 1350 and 2950 < np.nanmax(rpm) < 3000
    assert r.has_current and r.has_voltage
    assert f.battery is not None and f.battery.source == "BATTERY_STATUS"
    assert np.nanmin(f.battery.current_a) > 26 and np.nanmax(f.battery.current_a) < 74
    assert f.battery_count == 1
    assert f.capacity_param_as is None and "BAT_CAPACITY = -1" in f.capacity_note
