"""Bounded linear least squares that says what the data can identify.

``y = X theta + r`` with non-negative physical constants (lower bounds), solved with
:func:`scipy.optimize.least_squares` on unit-norm columns. Uncertainty from the Jacobian:
``cov = s^2 (J^T J)^-1`` with ``s^2 = SSR / (n - p)`` (independent residuals assumed; with
correlated residuals, e.g. a slowly varying model error, the figures are optimistic).

Identifiability, decided from the data: a set of free parameters is *identified* when
every estimate is at least ``min_t`` standard errors from zero and none is held at its
bound. Every subset of the parameters is fitted with the others fixed at their base values
(2^p small linear fits); the largest identified subset is kept, and among subsets of that
size the one with the smallest residual. The parameters left out keep their base values;
the report gives, for each, why the all-free fit could not pin it (at its bound, or its
relative uncertainty), the condition number of the column-scaled design and the strongest
correlation between the estimates.

Outliers (samples more than ``clip_sigma`` robust standard deviations from the fit, 1.4826
x the median absolute deviation) are left out iteratively and counted, never silently:
e.g. a sample right after a command step whose dv/dt the smoothing smeared.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

MIN_T = 3.0
"""An estimate must be >= 3 standard errors from zero (relative uncertainty <= 33%)."""
CLIP_SIGMA = 5.0
MAX_CLIPPED_FRACTION = 0.2


@dataclass(frozen=True)
class ParamSpec:
    """One column of the design: what its coefficient is called and where it may lie."""

    name: str
    """Field-like name, e.g. ``friction_torque_per_kt_a``."""
    label: str
    """As in the paper, e.g. ``T_f/kappa_T``."""
    unit: str
    base: float
    """The base profile's value: kept when the data cannot identify the parameter."""
    lower: float = 0.0


@dataclass(frozen=True)
class Estimate:
    name: str
    label: str
    unit: str
    value: float
    std: float | None
    """One standard error; None when the value is fixed (not identified)."""
    identified: bool
    base: float
    reason: str = ""
    """Why it is not identified (empty when it is)."""

    @property
    def relative_std(self) -> float | None:
        if self.std is None or self.value == 0:
            return None
        return self.std / abs(self.value)


@dataclass(frozen=True)
class LinearFit:
    estimates: tuple[Estimate, ...]
    fitted: FloatArray
    target: FloatArray
    used: BoolArray
    """Samples the final fit used (False: left out as outliers)."""
    rms: float
    """Residual RMS over the used samples, in the target's unit."""
    r_squared: float
    condition_number: float
    """Of the full design with unit-norm columns (all parameters free)."""
    strongest_correlation: tuple[str, str, float] | None
    """The pair of estimates most correlated in the all-free fit, and the coefficient."""

    @property
    def residuals(self) -> FloatArray:
        return self.target - self.fitted

    @property
    def outliers(self) -> int:
        return int(np.count_nonzero(~self.used))

    def value(self, name: str) -> float:
        return self.by_name(name).value

    def by_name(self, name: str) -> Estimate:
        for e in self.estimates:
            if e.name == name:
                return e
        raise KeyError(name)


def _solve(
    x: FloatArray, y: FloatArray, lower: FloatArray
) -> tuple[FloatArray, FloatArray | None, float]:
    """theta, its covariance (None if singular) and s^2, for unit-norm scaled columns."""
    n, p = x.shape
    if p == 0:
        r = y
        return np.zeros(0), np.zeros((0, 0)), float(r @ r) / max(n, 1)
    scale = np.linalg.norm(x, axis=0)
    scale[scale == 0] = 1.0
    xs = x / scale
    start = np.linalg.lstsq(xs, y, rcond=None)[0]
    lo = lower * scale
    start = np.maximum(start, lo + 1e-12 * np.maximum(np.abs(lo), 1.0))
    res = least_squares(
        lambda th: xs @ th - y, start, jac=lambda th: xs, bounds=(lo, np.inf), method="trf"
    )
    theta = res.x / scale
    r = y - x @ theta
    dof = max(n - p, 1)
    s2 = float(r @ r) / dof
    jtj = xs.T @ xs
    try:
        cov_s = np.linalg.inv(jtj) * s2
    except np.linalg.LinAlgError:
        return theta, None, s2
    cov = cov_s / np.outer(scale, scale)
    return theta, cov, s2


def _clipped_fit(
    x: FloatArray, y: FloatArray, lower: FloatArray, clip_sigma: float | None
) -> tuple[FloatArray, FloatArray | None, BoolArray]:
    used = np.ones(len(y), dtype=bool)
    theta, cov, _ = _solve(x, y, lower)
    if clip_sigma is None:
        return theta, cov, used
    floor = 1e-9 * max(float(np.sqrt(np.mean(y * y))), 1e-300)
    for _ in range(30):
        r = y - x @ theta
        med = float(np.median(r[used]))
        s = max(1.4826 * float(np.median(np.abs(r[used] - med))), floor)
        new = np.abs(r - med) <= clip_sigma * s
        if np.count_nonzero(~new) > MAX_CLIPPED_FRACTION * len(y) or np.array_equal(new, used):
            break
        used = new
        theta, cov, _ = _solve(x[used], y[used], lower)
    return theta, cov, used


def _diagnose(
    theta: FloatArray, cov: FloatArray | None, lower: FloatArray, min_t: float
) -> list[str]:
    """Per estimate: "" when identified, else why not (at its bound, or too uncertain)."""
    out = []
    for k in range(len(theta)):
        sd = math.sqrt(max(cov[k, k], 0.0)) if cov is not None else math.inf
        if theta[k] <= lower[k] + 1e-9 * max(sd, abs(lower[k]), 1e-300):
            out.append(f"the fit holds it at its bound {lower[k]:g}")
        elif not math.isfinite(sd):
            out.append("its uncertainty cannot be computed (singular design)")
        elif sd > 10.0 * abs(theta[k]):
            out.append(f"it is indistinguishable from 0 ({theta[k]:.3g} +- {sd:.2g})")
        elif sd > abs(theta[k]) / min_t:
            out.append(f"its uncertainty is {100 * sd / abs(theta[k]):.0f}% of the estimate")
        else:
            out.append("")
    return out


def _condition(x: FloatArray) -> float:
    if x.shape[1] == 0 or x.shape[0] == 0:
        return math.nan
    scale = np.linalg.norm(x, axis=0)
    scale[scale == 0] = 1.0
    return float(np.linalg.cond(x / scale))


def fit_linear(
    design: FloatArray,
    target: FloatArray,
    specs: tuple[ParamSpec, ...],
    *,
    min_t: float = MIN_T,
    clip_sigma: float | None = CLIP_SIGMA,
    fixed: dict[str, str] | None = None,
) -> LinearFit:
    """Fit ``target ~ design @ theta``; see the module docstring. ``fixed`` maps parameter
    names to a reason they must not be fitted (kept at their base value)."""
    x = np.asarray(design, dtype=float)
    y = np.asarray(target, dtype=float)
    if x.ndim != 2 or x.shape[1] != len(specs) or x.shape[0] != len(y):
        raise ValueError(
            f"design {x.shape} does not match {len(specs)} parameters, {len(y)} samples"
        )
    names = [s.name for s in specs]
    base = np.array([s.base for s in specs], dtype=float)
    lower = np.array([s.lower for s in specs], dtype=float)
    reasons: dict[str, str] = dict(fixed or {})
    free = [n not in reasons for n in names]

    # the all-free fit, for the diagnostics a user needs to see why something is dropped
    cond = _condition(x[:, free])
    strongest: tuple[str, str, float] | None = None
    idx = [i for i, f in enumerate(free) if f]
    _, cov_all, _ = _solve(x[:, idx], y, lower[idx])
    if cov_all is not None and len(idx) > 1:
        sd = np.sqrt(np.clip(np.diag(cov_all), 0, None))
        with np.errstate(invalid="ignore", divide="ignore"):
            corr = cov_all / np.outer(sd, sd)
        corr = np.nan_to_num(corr)
        np.fill_diagonal(corr, 0.0)
        ia, ja = (int(k) for k in np.unravel_index(int(np.argmax(np.abs(corr))), corr.shape))
        strongest = (names[idx[ia]], names[idx[ja]], float(corr[ia, ja]))

    # diagnosis of each parameter in the all-free fit: why it may not be identifiable
    idx_all = [i for i, f in enumerate(free) if f]
    theta_all, cov_all_c, _ = _clipped_fit(x[:, idx_all], y, lower[idx_all], clip_sigma)
    diagnosis = _diagnose(theta_all, cov_all_c, lower[idx_all], min_t)
    for k, i in enumerate(idx_all):
        if diagnosis[k]:
            reasons.setdefault(names[i], f"all parameters free, {diagnosis[k]}")

    best: tuple[float, list[int], FloatArray, FloatArray | None, BoolArray] | None = None
    for size in range(len(idx_all), -1, -1):
        if best is not None:
            break  # the largest identified set wins
        for subset in itertools.combinations(idx_all, size):
            cols = list(subset)
            fix = [i for i in range(len(specs)) if i not in subset]
            y_free = y - x[:, fix] @ base[fix] if fix else y
            theta, cov, used = _clipped_fit(x[:, cols], y_free, lower[cols], clip_sigma)
            if any(_diagnose(theta, cov, lower[cols], min_t)):
                continue
            r = (y_free - x[:, cols] @ theta)[used]
            rms = math.sqrt(float(r @ r) / max(len(r), 1))
            if best is None or rms < best[0]:
                best = (rms, cols, theta, cov, used)
    assert best is not None  # the empty subset is always valid
    _, idx, theta, cov, used = best
    for i in idx_all:
        if i not in idx:
            free[i] = False
            reasons.setdefault(
                names[i], "the others are identified with it fixed, not with it free"
            )
        else:
            reasons.pop(names[i], None)

    values = base.copy()
    stds: list[float | None] = [None] * len(specs)
    for k, i in enumerate(idx):
        values[i] = theta[k]
        stds[i] = math.sqrt(max(cov[k, k], 0.0)) if cov is not None else None
    fitted = x @ values
    r = (y - fitted)[used]
    yu = y[used]
    sst = float(np.sum((yu - yu.mean()) ** 2)) if len(yu) else 0.0
    r2 = 1.0 - float(r @ r) / sst if sst > 0 else math.nan
    estimates = tuple(
        Estimate(
            s.name,
            s.label,
            s.unit,
            float(values[i]),
            stds[i],
            free[i],
            s.base,
            "" if free[i] else reasons.get(s.name, ""),
        )
        for i, s in enumerate(specs)
    )
    return LinearFit(
        estimates=estimates,
        fitted=fitted,
        target=y,
        used=used,
        rms=float(np.sqrt(np.mean(r * r))) if len(r) else math.nan,
        r_squared=r2,
        condition_number=cond,
        strongest_correlation=strongest,
    )
