"""A vehicle's history: a weighted linear trend with its uncertainty, and the flights that
stand out from it.

Trend (:func:`weighted_trend`): y_k = a + b x_k fitted by weighted least squares with the
weights 1 / sigma_k^2 of each flight's own standard error (ordinary least squares when a
flight has none). The slope's standard error is the fit's sqrt((X^T W X)^-1)[1, 1],
multiplied by the Birge ratio sqrt(chi^2 / (n - 2)) when that is above 1: the flights then
scatter more than their own uncertainties say (a pack does not age exactly on a line, or
the per-flight errors are optimistic), and the slope is no surer than that scatter allows.
Needs 3 flights with a figure (1 degree of freedom) and two distinct x.

Outliers (:func:`robust_outliers`): a flight whose value is more than ``K_SIGMA`` robust
sigma from the vehicle's history, where the history is the Theil-Sen line through all of
its flights (the median of the pairwise slopes: a gradual drift, a pack ageing, is not an
outlier; one flight off the line barely moves it) and the robust sigma is 1.4826 x the
median absolute deviation of the residuals, with a floor of ``SIGMA_FLOOR`` of the median
value (a fleet of near-identical flights would otherwise flag measurement noise). Needs
``MIN_FLIGHTS_FOR_OUTLIERS`` flights with a value.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

K_SIGMA = 4.0
SIGMA_FLOOR = 0.01
MIN_FLIGHTS_FOR_OUTLIERS = 5
MIN_FLIGHTS_FOR_TREND = 3
MAD_TO_SIGMA = 1.4826


@dataclass(frozen=True)
class Trend:
    """y = intercept + slope x over the flights that have a figure."""

    slope: float | None
    slope_std: float | None
    intercept: float | None
    flights: int
    """Flights with a figure (the others are not in the fit)."""
    birge_ratio: float | None
    """sqrt(chi^2 / dof) of the weighted fit: > 1 when the flights scatter more than their
    own uncertainties (the slope's std is widened by it)."""
    note: str
    """How it was fitted, or why there is no slope."""

    def as_dict(self) -> dict[str, object]:
        return {
            "slope": self.slope,
            "slope_std": self.slope_std,
            "intercept": self.intercept,
            "flights": self.flights,
            "birge_ratio": self.birge_ratio,
            "note": self.note,
        }


def _none(flights: int, why: str) -> Trend:
    return Trend(None, None, None, flights, None, why)


def weighted_trend(
    x: Sequence[float | None], y: Sequence[float | None], std: Sequence[float | None]
) -> Trend:
    """The weighted linear trend of ``y`` against ``x`` (see the module docstring); the
    flights where x or y is None (or not finite) are left out."""
    rows = [
        (float(a), float(b), None if s is None else float(s))
        for a, b, s in zip(x, y, std, strict=True)
        if a is not None and b is not None and math.isfinite(a) and math.isfinite(b)
    ]
    n = len(rows)
    if n < MIN_FLIGHTS_FOR_TREND:
        return _none(
            n,
            f"no trend: {n} flight{'' if n == 1 else 's'} with a figure (needs >= {MIN_FLIGHTS_FOR_TREND})",
        )
    xs = np.array([r[0] for r in rows])
    ys = np.array([r[1] for r in rows])
    if float(np.ptp(xs)) == 0.0:
        return _none(n, "no trend: the flights with a figure are all at the same x")
    stds = [r[2] for r in rows]
    weighted = all(s is not None and math.isfinite(s) and s > 0 for s in stds)
    w = np.array([1.0 / s**2 for s in stds]) if weighted else np.ones(n)  # type: ignore[operator]
    design = np.column_stack([np.ones(n), xs])
    normal = design.T @ (design * w[:, None])
    cov = np.linalg.inv(normal)
    coef = cov @ (design.T @ (w * ys))
    resid = ys - design @ coef
    dof = n - 2
    if weighted:
        birge = math.sqrt(float(np.sum(w * resid**2)) / dof) if dof > 0 else math.inf
        scale = max(1.0, birge)
        how = "weighted by each flight's 1/std^2"
    else:
        # no per-flight uncertainty: the scatter alone says how sure the slope is
        birge = None
        scale = math.sqrt(float(np.sum(resid**2)) / dof) if dof > 0 else math.inf
        how = "unweighted (a flight has no standard error), the std from the scatter"
    slope_std = math.sqrt(float(cov[1, 1])) * scale
    widened = f", std widened by the Birge ratio {birge:.2f}" if birge and birge > 1 else ""
    return Trend(
        float(coef[1]),
        slope_std,
        float(coef[0]),
        n,
        birge,
        f"linear fit over {n} flights, {how}{widened}",
    )


@dataclass(frozen=True)
class OutlierCheck:
    flagged: tuple[bool, ...]
    """Per flight, in the order given (False where the value is None)."""
    residual_sigma: tuple[float | None, ...]
    """Each flight's distance from the history line in robust sigma."""
    sigma: float | None
    note: str


def robust_outliers(values: Sequence[float | None], k_sigma: float = K_SIGMA) -> OutlierCheck:
    """Flag the values far from the Theil-Sen line through them (module docstring); their
    order is the flights' order in time."""
    from scipy.stats import theilslopes

    idx = [i for i, v in enumerate(values) if v is not None and math.isfinite(v)]
    n = len(values)
    if len(idx) < MIN_FLIGHTS_FOR_OUTLIERS:
        return OutlierCheck(
            (False,) * n,
            (None,) * n,
            None,
            f"not judged: {len(idx)} flights with a figure (needs >= {MIN_FLIGHTS_FOR_OUTLIERS})",
        )
    x = np.array(idx, dtype=float)
    y = np.array([values[i] for i in idx], dtype=float)
    slope, intercept = theilslopes(y, x)[:2]
    resid = y - (intercept + slope * x)
    mad_sigma = MAD_TO_SIGMA * float(np.median(np.abs(resid - np.median(resid))))
    floor = SIGMA_FLOOR * abs(float(np.median(y)))
    sigma = max(mad_sigma, floor)
    flagged = [False] * n
    dist: list[float | None] = [None] * n
    for i, r in zip(idx, resid, strict=True):
        d = float(r) / sigma if sigma > 0 else 0.0
        dist[i] = d
        flagged[i] = abs(d) > k_sigma
    which = (
        "1.4826 MAD" if mad_sigma >= floor else f"the floor {100 * SIGMA_FLOOR:g}% of the median"
    )
    return OutlierCheck(
        tuple(flagged),
        tuple(dist),
        sigma,
        f"beyond {k_sigma:g} robust sigma of the Theil-Sen line through the vehicle's "
        f"{len(idx)} flights (sigma {sigma:.4g}: {which})",
    )
