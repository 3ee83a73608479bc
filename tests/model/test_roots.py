"""model.roots.brentq_floats is scipy's brentq on plain floats: the same root, bit for bit
(the flight-time fallback's results must not move when scipy is no longer imported)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from uav_energy.errors import InfeasibleError
from uav_energy.model.kibam import flow_rate_per_s, wells_scalar
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.model.roots import brentq_floats

RTOL = 4 * np.finfo(float).eps


@settings(max_examples=500, deadline=None)
@given(
    st.floats(0.05, 0.95),  # splitting factor
    st.floats(1e-7, 1e-2),  # rate constant k_F
    st.floats(1.0, 1e5),  # y1
    st.floats(0.0, 1e5),  # y2
    st.floats(0.1, 500.0),  # discharge current
    st.floats(0.0, 0.9),  # reserve as a fraction of y1
    st.sampled_from([1e-9, 1e-6, 1e-13]),  # xtol
)
def test_the_root_of_a_kibam_discharge_equals_scipys_bit_for_bit(w, kf, y1, y2, i, frac, xtol):
    battery = replace(PHANTOM2_E300.battery, splitting_factor=w, rate_constant_per_s=kf)
    k = flow_rate_per_s(battery)
    target = frac * y1

    def excess(t: float) -> float:
        return wells_scalar(w, k, y1, y2, -i, t)[0] - target

    hi = (y1 + y2 - target) / i
    assert excess(0.0) > 0.0
    if excess(hi) > 0.0:
        return  # the caller returns hi itself then; no root finding
    want = brentq(excess, 0.0, hi, xtol=xtol, rtol=RTOL, maxiter=200)
    assert brentq_floats(excess, 0.0, hi, xtol, RTOL, 200) == want


@pytest.mark.parametrize(
    ("f", "a", "b"),
    [
        (lambda x: x * x - 2.0, 0.0, 2.0),
        (lambda x: math.cos(x) - x, 0.0, 1.0),
        (lambda x: x**3 - 2 * x - 5, 2.0, 3.0),
        (lambda x: math.exp(x) - 1e6, 0.0, 20.0),
        (lambda x: -((x - 0.3) ** 3), -1.0, 1.0),  # flat at the root: 100+ steps
        (lambda x: x, -1.0, 0.0),  # a root at an end
    ],
)
def test_textbook_roots_equal_scipys_bit_for_bit(f, a, b):
    for xtol in (1e-12, 1e-9, 1e-3):
        want = brentq(f, a, b, xtol=xtol, rtol=RTOL, maxiter=200)
        assert brentq_floats(f, a, b, xtol, RTOL, 200) == want


def test_no_bracket_nan_and_no_convergence_are_the_projects_errors():
    with pytest.raises(InfeasibleError, match="same sign"):
        brentq_floats(lambda x: x * x + 1.0, -1.0, 1.0, 1e-9, RTOL, 100)
    with pytest.raises(InfeasibleError, match="NaN"):
        brentq_floats(lambda x: math.nan if x > 0.5 else x - 0.7, 0.0, 1.0, 1e-9, RTOL, 100)
    with pytest.raises(InfeasibleError, match="no convergence"):
        brentq_floats(lambda x: -((x - 0.3) ** 3), -1.0, 1.0, 1e-12, RTOL, 3)
