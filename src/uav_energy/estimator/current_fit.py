"""The current model learnt online against the measured battery current (issue 17).

No real vehicle matches its profile. Eq. current is linear in four motor ratios, (T_f,
D_f, kappa_0, J) / kappa_T (:func:`uav_energy.model.motor.current_ratios`); the battery
also feeds the avionics, a constant current on top (on a real PX4 log ~29 A). Those five
numbers are the state of a Kalman filter:

- prior: the profile's values, 30% (ratios) and 15 A (avionics) one sigma;
- each battery report is one measurement: the measured current against the model current
  at the rotor speeds of that instant (``model.load``: the paper's accounting is linear in
  the state, the power balance is linearised around it);
- a random walk (``WALK_PER_S``) lets the vehicle change slowly (a warming motor, a
  gimbal switched on) and keeps the filter listening;
- the update moves the state only along the directions the data excite: a steady hover
  reveals one sum, not each ratio, and the rest keeps its prior value (and its
  uncertainty, which grows slowly with the walk, not the value);
- robust: a sentinel or non-finite current is skipped, a report more than ``GATE_SIGMA``
  sigmas from the model is an outlier (counted, not used; a run of them is a change of
  regime and opens the filter again), a current frozen while the rotors change is stale,
  and a constant sensor offset is what the avionics term absorbs.

The filter knows nothing about the monitor; the monitor hands it regressors and reads
back a motor and an avionics current (:meth:`CurrentFit.vehicle`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from uav_energy.model.load import battery_current_in_ratios
from uav_energy.model.motor import CURRENT_RATIOS, current_ratios, with_current_ratios
from uav_energy.model.params import AvionicsParams, VehicleParams

PRIOR_SCALE_REL_SIGMA = 0.25
"""The profile's motor current is off by a common factor, most likely: one sigma 25%..."""
PRIOR_RATIO_REL_SIGMA = 0.10
"""...and each ratio on its own by less (its shape: 10%)."""
PRIOR_AVIONICS_SIGMA_A = 5.0
RESCALED_RATIO_REL_SIGMA = 0.3
"""Each ratio's own sigma once the filter started at a coarse scale (:meth:`CurrentFit.rescale`)."""
WALK_PER_S = (5e-4, 5e-4, 5e-4, 5e-4, 0.01)
"""Random walk per sqrt(second): relative for the ratios, in A for the avionics."""
NOISE_A = 0.3
NOISE_REL = 0.03
"""Measurement noise: the sensor and what the model leaves out, 0.3 A + 3% of the current."""
INERTIA_INDEX = 3
"""J/kappa_T (this entry of the state) is not learnt from the battery current: it shows only while the rotors change
speed, which the monitor sees through a 0.2 s low-pass of dv/dt that lags the current. Learnt
from it, it fell to 4% of its value on the matched vehicle (the bundled survey) in 200 s;
the profile's (or a calibration's, which fits dv/dt offline) is kept."""
GATE_SIGMA = 5.0
REGIME_CHANGE_AFTER = 10
"""Consecutive outlier reports (a window counts its reports) that mean the vehicle changed
(a payload dropped): open again."""
STALE_AFTER = 5
REOPEN_AVIONICS_A = 10.0
BIAS_DECAY = 0.9
BIAS_LIMIT = 1.0
"""The mean normalised residual over ~10 reports beyond 1: the model is off, not noisy."""
"""What a new regime may have added (a payload, a heater): the avionics sigma it reopens."""
STALE_REL = 0.05
PLAUSIBLE_SHARE = 0.1
"""A tenth: the real ArduPilot quad draws a quarter of the profile's motor current (0.3 had
refused it); a dead sensor reads ~0."""
RATIO_FLOOR = 1e-3
"""A ratio stays above a thousandth of the profile's (0 is not a motor, and the model's
parameters must stay positive)."""
SENTINEL_A = 1000.0
NAMES = (*CURRENT_RATIOS, "avionics_a")


@dataclass(frozen=True)
class CurrentFitState:
    """The learnt current model at one instant, for sinks and the summary."""

    values: tuple[float, ...]
    sigmas: tuple[float, ...]
    prior: tuple[float, ...]
    updates: int
    outliers: int
    stale: int
    residual_rms_a: float | None
    """RMS of the last ~50 innovations (measured - model), None before any: of the
    windows' time means when the monitor feeds it (:mod:`.current_window`)."""
    windows: int = 0
    """The measurements used (windows of reports; ``updates`` counts their reports)."""
    start_scale: float = 1.0
    """The coarse scale the filter started the profile's motor ratios at (1: none)."""

    def as_dict(self) -> dict[str, object]:
        return {
            "names": list(NAMES),
            "values": list(self.values),
            "sigmas": list(self.sigmas),
            "prior": list(self.prior),
            "updates": self.updates,
            "outliers": self.outliers,
            "stale": self.stale,
            "residual_rms_a": self.residual_rms_a,
            "windows": self.windows,
            "start_scale": self.start_scale,
        }


class CurrentFit:
    """Kalman filter over the motor's current ratios and the avionics current."""

    def __init__(self, vehicle: VehicleParams, mode: str = "paper") -> None:
        self.base = vehicle
        self.mode = mode
        prior = np.array([*current_ratios(vehicle.motor), vehicle.avionics.current_a])
        self.prior = prior
        own = np.abs(prior[:4]) * PRIOR_RATIO_REL_SIGMA
        common = np.r_[prior[:4], 0.0] * PRIOR_SCALE_REL_SIGMA
        self._walk_scale = np.array([*np.abs(prior[:4]), 1.0]) * np.array(WALK_PER_S)
        self.x = prior.copy()
        self.start = prior.copy()
        """Where the filter started: the prior, or the prior at a coarse scale (:meth:`rescale`)."""
        self.scale = 1.0
        self.P = np.diag(np.r_[own, PRIOR_AVIONICS_SIGMA_A] ** 2) + np.outer(common, common)
        self.updates = 0
        self.windows = 0
        self.ratios_learnt = False
        """An update moved the ratios (:meth:`rescale` is refused from then on)."""
        self.shifts = 0
        self._bias = 0.0
        self.outliers = 0
        self.stale = 0
        self._run_out = 0
        self._last_t_ns: int | None = None
        self._last_current: float | None = None
        self._same = 0
        self._last_key: float | None = None
        self._floor = np.abs(prior[:4]) * RATIO_FLOOR
        self._innov2 = 0.0
        self._innov_w = 0.0
        self.version = 0
        """Counts the accepted updates: the monitor rebuilds its vehicle when it changes."""

    # --- the measurement ----------------------------------------------------------------
    def design(
        self,
        speeds: Sequence[float],
        accels: Sequence[float],
        spinning: Sequence[bool],
        pack_v: float | None,
    ) -> tuple[np.ndarray, float]:
        """(H, h): the gradient of the model current in the state (J/kappa_T's entry 0: it
        is kept, ``INERTIA_INDEX``), and the model current without the comm load, from
        :func:`uav_energy.model.load.battery_current_in_ratios`."""
        current, grad = battery_current_in_ratios(
            self.base,
            self.x[:4].tolist(),
            float(self.x[4]),
            speeds,
            accels,
            spinning,
            self.mode,  # type: ignore[arg-type]
            pack_v,
        )
        h = np.array(grad)
        h[INERTIA_INDEX] = 0.0
        return h, current

    def usable(self, t_ns: int, measured_a: float) -> bool:
        """A new, finite, non-sentinel report (worth the regressors)."""
        if not math.isfinite(measured_a) or abs(measured_a) >= SENTINEL_A:
            return False
        return self._last_t_ns is None or t_ns > self._last_t_ns

    def update(
        self,
        t_ns: int,
        measured_a: float,
        h: np.ndarray,
        model: float,
        load_key: float = 0.0,
        *,
        reports: int = 1,
        independent: float | None = None,
        extra_var: float = 0.0,
        check_stale: bool = True,
    ) -> bool:
        """One measurement: ``measured_a`` against the ``model`` current (comm load
        included) whose Jacobian in the state is ``h``; ``load_key`` is what the load
        depends on (the rotor speeds' sum), for the frozen-sensor check. A window's time
        means (the monitor's, :mod:`.current_window`) stand for ``reports`` report
        intervals, of which ``independent`` (default: all) count as independent: their noise
        is a report's over that, plus ``extra_var`` (A^2: what a transient in the window
        leaves unexplained); the updates and the outliers count reports. True when it was
        used."""
        if not self.usable(t_ns, measured_a):
            return False
        dt = 0.0 if self._last_t_ns is None else (t_ns - self._last_t_ns) / 1e9
        self._last_t_ns = t_ns
        if dt > 0:
            self.P[np.diag_indices(5)] += (self._walk_scale**2) * min(dt, 600.0)
        if check_stale and self.check_stale(measured_a, load_key):
            self.stale += reports
            return False
        nu = measured_a - model
        n = reports if independent is None else independent
        r = (NOISE_A + NOISE_REL * abs(measured_a)) ** 2 / max(n, 1.0) + extra_var
        s = float(h @ self.P @ h) + r
        if nu * nu > GATE_SIGMA**2 * s:
            self.outliers += reports
            self._run_out += reports
            motors = float(h[:4] @ self.x[:4])
            if self._run_out < REGIME_CHANGE_AFTER or not self._plausible(measured_a, motors):
                return False
            # the vehicle changed: forget part of what was learnt, then take this one
            self.P += np.diag(np.r_[np.abs(self.start[:4]) * 0.1, REOPEN_AVIONICS_A] ** 2)
            s = float(h @ self.P @ h) + r
        self._run_out = 0
        # residuals that keep one sign are a shift the walk is too slow for (a payload
        # switched on within the gate): open the avionics term again
        self._bias = BIAS_DECAY * self._bias + (1.0 - BIAS_DECAY) * nu / math.sqrt(s)
        if abs(self._bias) > BIAS_LIMIT:
            self.shifts += 1
            self._bias = 0.0
            self.P[4, 4] += (REOPEN_AVIONICS_A / 2.0) ** 2
            s = float(h @ self.P @ h) + r
        ph = self.P @ h
        k = ph / s
        self.x = self.x + k * nu
        if self.scale != 1.0 and self.x[4] < 0.0 and self.P[4, 4] > 0.0:
            # a current drawn backwards is not physical. Started from a coarse scale, each
            # ratio's own sigma is wide and the friction trades with the avionics (one
            # constant while all rotors turn): clipping the avionics alone leaves the
            # friction where that trade put it, and on jittery speeds the model ratcheted
            # 20% above the measurement. There the state is projected onto avionics = 0
            # along its covariance; on the profile's prior the clip stays (the simulator
            # bench is better with it: 0.57% against 0.78% worst on seed 18)
            self.x = self.x - self.P[:, 4] * (self.x[4] / self.P[4, 4])
        # a torque that helps the rotor turn is not physical
        self.x[:4] = np.maximum(self.x[:4], self._floor)
        self.x[4] = max(self.x[4], 0.0)
        # P - k s k^T, kept symmetric (the Joseph form's two 5x5 products cost more than
        # the rest of the update; with a scalar measurement this form is as stable here)
        p = self.P - np.outer(k, ph)
        self.P = 0.5 * (p + p.T)
        self.updates += reports
        self.windows += 1
        if np.any(h[:4] != 0.0):
            self.ratios_learnt = True
        self.version += 1
        decay = math.exp(-1.0 / 50.0)
        self._innov2 = self._innov2 * decay + nu * nu
        self._innov_w = self._innov_w * decay + 1.0
        return True

    def _plausible(self, measured_a: float, motors_a: float) -> bool:
        """A new regime the rotors can explain: a measured current of at least
        ``PLAUSIBLE_SHARE`` of the model's motor current (a sensor that died reads ~0 A;
        following it would teach the model that motors run on nothing). With the rotors at
        rest any current is plausible (what the avionics draw)."""
        return measured_a >= PLAUSIBLE_SHARE * motors_a

    def check_stale(self, measured_a: float, load_key: float) -> bool:
        """The same current again and again (``STALE_AFTER`` reports) while the rotors
        (``load_key``: their speeds' sum) moved by more than ``STALE_REL``: a frozen sensor.
        Called once per report, in order."""
        if self._last_current is not None and measured_a == self._last_current:
            self._same += 1
        else:
            self._same = 0
            self._last_key = load_key
        self._last_current = measured_a
        if self._same < STALE_AFTER or self._last_key is None:
            return False
        return abs(load_key - self._last_key) > STALE_REL * max(abs(self._last_key), 1.0)

    def rescale(self, scale: float) -> bool:
        """Start from the profile's motor ratios times ``scale`` (a vehicle off by a common
        factor beyond the prior's reach: another motor, another propeller, a mis-scaled
        sensor), with the prior's common-scale uncertainty around it and each ratio's own
        widened to ``RESCALED_RATIO_REL_SIGMA`` (that far from its profile, it is not the
        profile's motor in its shape either); 1 is the profile's prior again. Only before
        any update that taught the ratios (updates with the rotors at rest taught the
        avionics alone, which stays): what was learnt is not thrown away. True when done."""
        if self.ratios_learnt or not (math.isfinite(scale) and scale > 0):
            return False
        f = np.r_[np.full(4, scale), 1.0]
        self.scale = float(scale)
        self.start = self.prior * f
        self.x[:4] = self.start[:4]
        rel = PRIOR_RATIO_REL_SIGMA if scale == 1.0 else RESCALED_RATIO_REL_SIGMA
        own = np.abs(self.start[:4]) * rel
        common = self.start[:4] * PRIOR_SCALE_REL_SIGMA
        self.P[:4, :4] = np.diag(own**2) + np.outer(common, common)
        self._walk_scale = np.array([*np.abs(self.start[:4]), 1.0]) * np.array(WALK_PER_S)
        self.version += 1
        return True

    # --- what was learnt ----------------------------------------------------------------
    def vehicle(self) -> VehicleParams:
        """The base vehicle with the learnt motor ratios and avionics current."""
        motor = with_current_ratios(self.base.motor, self.x[:4].tolist())
        return replace(self.base, motor=motor, avionics=AvionicsParams(current_a=float(self.x[4])))

    def load_sigma_a(self, h: np.ndarray) -> float:
        """1-sigma uncertainty of the model current whose Jacobian is ``h``."""
        return math.sqrt(max(float(h @ self.P @ h), 0.0))

    def state(self) -> CurrentFitState:
        rms = math.sqrt(self._innov2 / self._innov_w) if self._innov_w > 0 else None
        return CurrentFitState(
            tuple(float(v) for v in self.x),
            tuple(float(math.sqrt(max(p, 0.0))) for p in np.diag(self.P)),
            tuple(float(v) for v in self.prior),
            self.updates,
            self.outliers,
            self.stale,
            rms,
            self.windows,
            self.scale,
        )
