"""What the monitor learns of the vehicle it watches, and when it applies it.

Two filters (:mod:`.current_fit`: the current model; :mod:`.pack_fit`: the packs' charge and
what one can give) and one decision: whether to learn at all (``MonitorConfig.adapt``: on,
off, or on once the vehicle measures something), and when what was learnt has moved enough
to be worth a new vehicle (re-pricing a mission costs more than a filter update, so the
vehicle is rebuilt when the model current or the drawable charge moved by more than
``REBUILD_REL``, not at every report).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from uav_energy.errors import ParameterError
from uav_energy.estimator.coarse_scale import RANGE, CoarseScale
from uav_energy.estimator.current_fit import INERTIA_INDEX, CurrentFit, CurrentFitState
from uav_energy.estimator.current_window import CurrentWindow, Segment, WindowAccumulator
from uav_energy.estimator.pack_fit import PackFit, PackFitState
from uav_energy.model.load import paper_current_from_regressor_sums
from uav_energy.model.params import VehicleParams
from uav_energy.samples import CAPACITY_PARAMS

REBUILD_REL = 0.002
TRANSIENT_REL = 0.3
"""A window whose halves' model currents differ by more than this (of the larger) holds a
real transient (a take-off, a climb started): left out, counted in ``transients``."""
INERTIAL_REL = 0.01
LAG_S = 0.1
"""A window's halves that differ by less are weighted down as if the sensor lagged the model
by this: the noise gains (LAG_S x the model's rate of change)^2."""
NOISE_CORRELATION_S = 0.5
"""What the model leaves out does not average away over reports closer than this: a window
counts as one independent report per this much of its length at most (the simulator's
2 Hz reports: each; a real log's 10 Hz: one in five)."""


@dataclass(frozen=True)
class ModelFit:
    """The learnt vehicle at one instant: for the /energy/model topic, the dashboard's model
    fit panel and the summary."""

    time_ns: int
    adapting: bool
    note: str
    """What is being learnt, or why nothing is."""
    current: CurrentFitState | None
    pack: PackFitState | None
    model_current_sigma_a: float | None
    """1-sigma of the model current now from the parameters' uncertainty."""

    def as_dict(self) -> dict[str, object]:
        return {
            "time_ns": self.time_ns,
            "adapting": self.adapting,
            "note": self.note,
            "current": None if self.current is None else self.current.as_dict(),
            "pack": None if self.pack is None else self.pack.as_dict(),
            "model_current_sigma_a": self.model_current_sigma_a,
        }


class Adaptation:
    def __init__(self, vehicle: VehicleParams, mode: str, pack_count: int, adapt: bool | None):
        self.base = vehicle
        self.setting = adapt
        self.current = CurrentFit(vehicle, mode)
        self.pack = PackFit(vehicle.battery, pack_count)
        self._applied_current = self.current.x.copy()
        self._applied_drawable = self.pack.drawable_as
        self._h: np.ndarray | None = None
        self._windows = WindowAccumulator(per_rotor=mode != "paper")
        self._coarse = CoarseScale()
        self._rebuild_now = False
        self._last_comm_a = 0.0
        """The coarse scale changed, or the first update came: the vehicle is rebuilt at once,
        not at the next period (the model's current until then is charge drawn for good)."""
        self.transients = 0
        self._sigma_cache: tuple[int, float] | None = None
        self.rejected = 0
        self.frozen = False
        """Learn no more: the vehicle as learnt so far stays (validate's held-out part)."""
        self.notes: list[str] = []
        """What the monitor concluded of the vehicle beside the filters (its pack count)."""

    @property
    def on(self) -> bool:
        return self.setting is not False

    @property
    def pending(self) -> bool:
        """A report waits for the next rotor sample."""
        return self._windows.pending

    @property
    def rebuild_now(self) -> bool:
        """The coarse scale moved or the filter learnt for the first time: the vehicle is
        worth rebuilding before the next period."""
        return self._rebuild_now

    def on_rotors(
        self,
        t_ns: int,
        speeds: Sequence[float],
        accels: Sequence[float],
        spinning: Sequence[bool],
    ) -> None:
        """A rotor sample: nothing to do unless a report waits for it (the hot path)."""
        windows = self._windows
        if windows.pending:
            self._after(windows.rotor(t_ns, speeds, accels, spinning))

    def observe_current(
        self,
        t_ns: int,
        measured_a: float,
        comm_a: float,
        pack_v: float | None,
        rotors_ns: int,
        speeds: Sequence[float],
        accels: Sequence[float],
        spinning: Sequence[bool],
    ) -> None:
        """A battery report with fresh rotor speeds (those of ``rotors_ns``): into its window
        with the rotors of its instant, and the window (its means) into the filter when it
        is complete (:mod:`.current_window`)."""
        if not self.on or self.frozen or not self.current.usable(t_ns, measured_a):
            return
        self._last_comm_a = comm_a
        windows = self._windows
        stale = self.current.check_stale(measured_a, sum(speeds))
        self._after(
            windows.report(
                t_ns, measured_a, stale, comm_a, pack_v, rotors_ns, speeds, accels, spinning
            )
        )

    def _after(self, window: CurrentWindow | None) -> None:
        if self._windows.closed is not None:
            self._on_segment()
        if window is not None:
            self._take(window)

    def _design(self, w: CurrentWindow) -> tuple[np.ndarray, float]:
        """(H, model): the window's mean regressors as the filter's Jacobian (J/kappa_T's
        entry 0, ``INERTIA_INDEX``) and the model's mean current, comm load included."""
        fit = self.current
        if fit.mode == "paper":
            model, grad = paper_current_from_regressor_sums(
                fit.x[:4].tolist(), float(fit.x[4]), w.regressors
            )
            h = np.array(grad)
            h[INERTIA_INDEX] = 0.0
        else:
            speeds, accels, spinning = w.rotors()
            h, model = fit.design(speeds, accels, spinning, w.pack_v)
        return h, model + w.comm_a

    def _halves_a(self, w: CurrentWindow) -> tuple[float, float]:
        """The model's motor current in each half of the window (the paper's accounting: a
        transient's measure, not the measurement)."""
        x = self.current.x[:4].tolist()
        return (
            paper_current_from_regressor_sums(x, 0.0, w.first.regressors)[0],
            paper_current_from_regressor_sums(x, 0.0, w.second.regressors)[0],
        )

    def _take(self, w: CurrentWindow) -> None:
        """A complete window: left out when stale or across a real transient (the halves'
        model currents more than ``TRANSIENT_REL`` apart: a take-off; a rotor that stopped
        or started in it: a step in the load that reports at 2 Hz cannot place), weighted
        down by how
        much they differ otherwise (a sensor that lags the model by ``LAG_S`` would leave
        that much), and held back while the coarse scale is being decided."""
        if w.stale:
            self.current.stale += w.intervals
            return
        a, b = self._halves_a(w)
        n = w.regressors[0]
        if (
            abs(b - a) > TRANSIENT_REL * max(abs(a), abs(b), 1.0)
            or abs(n - round(n)) > 1e-6
            or self._accelerating(w.first)
            or self._accelerating(w.second)
        ):
            self.transients += w.intervals
            return
        motors = 0.5 * (a + b)
        if motors > 0.0 and w.measured_a - w.comm_a - self.current.x[4] < RANGE[0] * motors:
            # a sensor that reads nothing while the rotors turn: not a motor to learn
            self.current.outliers += w.intervals
            return
        coarse = self._coarse
        if not coarse.decided:
            if coarse.hold(w):
                if coarse.ready:
                    self._decide_scale()
                return
            if coarse.decided:  # nothing to wait for: the profile's scale
                self._decide_scale()
        self._update(w)

    def _accelerating(self, seg: Segment) -> bool:
        """The rotors' mean inertial current over a half-window (J dv/dt / kappa_T, the
        signed dv/dt at the reports' instants averaged: a jitter's cancels, a climb's does
        not) is more than ``INERTIAL_REL`` of the current: the sensor lags it, and the
        half-window says more about that lag than about the steady model."""
        inertial = self.current.x[INERTIA_INDEX] * seg.regressors[3]
        return abs(inertial) > max(INERTIAL_REL * abs(seg.measured_a), 0.2)

    def _update(self, w: CurrentWindow) -> None:
        a, b = self._halves_a(w)
        h, model = self._design(w)
        lag = LAG_S * (b - a) / (0.5 * w.duration_s)
        used = self.current.update(
            w.end_ns,
            w.measured_a,
            h,
            model,
            w.regressors[1],
            reports=w.intervals,
            independent=min(w.intervals, w.duration_s / NOISE_CORRELATION_S),
            extra_var=lag * lag,
            check_stale=False,
        )
        if used:
            if self._h is None:
                self._rebuild_now = True
            self._h = h

    # --- the coarse scale (:mod:`.coarse_scale`) ------------------------------------------
    def _on_segment(self) -> None:
        seg = self._windows.closed
        self._windows.closed = None
        coarse = self._coarse
        if seg is None or coarse.decided:
            return
        fit = self.current
        motors = paper_current_from_regressor_sums(fit.prior[:4].tolist(), 0.0, seg.regressors)
        other = float(fit.x[4]) + self._last_comm_a
        coarse.segment(seg, self._windows.rotors, motors[0], other)
        scale = coarse.scale()
        if scale != fit.scale and fit.rescale(scale):
            self._rebuild_now = True
        if coarse.ready:
            self._decide_scale()

    def _decide_scale(self) -> None:
        coarse = self._coarse
        note = coarse.note(self.current.scale)
        if note is not None:
            self.notes.append(note)
        for w in coarse.decide():
            self._update(w)

    def observe_param(self, name: str, value: float) -> bool:
        """A vehicle parameter: the first pack's capacity (mAh; PX4's -1 is unset) is the
        vehicle's own statement of the drawable charge. True when it was taken."""
        if not self.on or self.frozen or name not in CAPACITY_PARAMS or not value > 0:
            return False
        return self.pack.set_stated(value * 3.6, f"{name} = {value:g} mAh (the vehicle's)")

    def observe_pack(self, pack: int, fill: float, consumed_as: float) -> bool:
        return self.on and not self.frozen and self.pack.observe(pack, fill, consumed_as)

    def vehicle_if_moved(self) -> VehicleParams | None:
        """A new vehicle when what was learnt moved by more than ``REBUILD_REL`` since the
        last one (None otherwise)."""
        if not self.on:
            return None
        moved = self._rebuild_now
        self._rebuild_now = False
        h = self._h
        if h is not None and self.current.updates:
            before = float(h @ self._applied_current)
            after = float(h @ self.current.x)
            moved = abs(after - before) > REBUILD_REL * max(abs(before), 1.0)
        drawable = self.pack.drawable_as
        if abs(drawable - self._applied_drawable) > REBUILD_REL * self._applied_drawable:
            moved = True
        if not moved:
            return None
        self._applied_current = self.current.x.copy()
        self._applied_drawable = drawable
        return self.vehicle()

    def vehicle(self, latest: bool = False) -> VehicleParams:
        """The vehicle as learnt (as last applied; ``latest``: as the filters have it now:
        what ``--profile-out`` writes). Values the model cannot take (a parameter pushed
        out of its range) leave the profile's in place, counted in ``rejected``."""
        try:
            fit = self.current
            v = fit.vehicle() if fit.updates or fit.scale != 1.0 else self.base
        except ParameterError:
            self.rejected += 1
            v = self.base
        b = v.battery
        drawable = self.pack.drawable_as if latest else self._applied_drawable
        name = f"{self.base.name}-learnt" if latest else v.name
        return replace(
            v, name=name, battery=replace(b, capacity_as=float(drawable / b.splitting_factor))
        )

    def model_current_sigma_a(self) -> float | None:
        """1-sigma of the model current at the last operating point a report was used at
        (computed once per update: a monitor asks at every prediction)."""
        if self._h is None or not self.current.updates:
            return None
        version = self.current.version
        if self._sigma_cache is None or self._sigma_cache[0] != version:
            self._sigma_cache = (version, self.current.load_sigma_a(self._h))
        return self._sigma_cache[1]

    def snapshot(self, t_ns: int, have_rotors: bool = True) -> ModelFit:
        cur = self.current.state() if self.current.updates else None
        pk = self.pack.state() if self.pack.packs_seen_any() else None
        return ModelFit(
            t_ns, self.on, self.note(have_rotors), cur, pk, self.model_current_sigma_a()
        )

    def note(self, have_rotors: bool = True) -> str:
        if not self.on:
            return "off (--adapt off): the profile is trusted"
        parts = []
        if self.current.updates:
            parts.append(
                f"current model from {self.current.updates} battery reports"
                + (f" ({self.current.outliers} outliers left out)" if self.current.outliers else "")
            )
        elif not have_rotors:
            parts.append("current model: not learnt (no rotor speeds to compare the current with)")
        else:
            parts.append("current model: the profile's (no measured battery current yet)")
        if self.pack.prior_source != "profile":
            parts.append(f"drawable charge stated by {self.pack.prior_source}")
        if not self.pack.packs_seen_any():
            parts.append("packs: the profile's full packs (no remaining % reported yet)")
        elif self.pack.steps:
            parts.append(
                f"drawable charge from {self.pack.steps} remaining-% steps; "
                "splitting factor and rate constant kept (one flight does not separate them)"
            )
        else:
            parts.append("pack charge from the first report; drawable charge still the profile's")
        return "; ".join(parts + self.notes)
