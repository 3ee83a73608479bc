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
from uav_energy.estimator.current_fit import INERTIA_INDEX, CurrentFit, CurrentFitState
from uav_energy.estimator.pack_fit import PackFit, PackFitState
from uav_energy.model.params import VehicleParams
from uav_energy.samples import CAPACITY_PARAMS

REBUILD_REL = 0.002
TRANSIENT_REL = 0.03
INERTIAL_REL = 0.01
MAX_GAP_NS = 2_000_000_000
"""Rotor samples further apart than this around a report: the load between them is not
known well enough to interpolate (2 s: rotor data at 1 Hz still teach)."""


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
        self._pending: tuple[int, float, int, np.ndarray, float, float, float | None] | None = None
        self.transients = 0
        self._sigma_cache: tuple[int, float] | None = None
        self.rejected = 0
        self.frozen = False
        """Learn no more: the vehicle as learnt so far stays (validate's held-out part)."""
        self.notes: list[str] = []
        """What the monitor concluded of the vehicle beside the filters (its pack count)."""

    @property
    def pending(self) -> bool:
        return self._pending is not None

    @property
    def on(self) -> bool:
        return self.setting is not False

    def hold_current(
        self,
        t_ns: int,
        measured_a: float,
        rotors_ns: int,
        speeds: Sequence[float],
        accels: Sequence[float],
        spinning: Sequence[bool],
        comm_a: float,
        pack_v: float | None,
    ) -> None:
        """A battery report at ``t_ns``, after the rotor sample of ``rotors_ns``: it is
        compared with the model at its own instant once the next rotor sample arrives
        (:meth:`resolve_current`), the rotors interpolated in between. Compared with the
        rotors of an earlier instant instead, every change of load shows as a residual and
        the fit leans on it (measured on the bundled survey: 1 A of bias in 100 A)."""
        if not self.on or self.frozen or not self.current.usable(t_ns, measured_a):
            return
        if self._accelerating(accels, spinning, measured_a):
            self.transients += 1
            return
        h, model = self.current.design(speeds, accels, spinning, pack_v)
        if t_ns == rotors_ns:  # the rotors of this very instant: nothing to interpolate
            if self.current.update(t_ns, measured_a, h, model + comm_a, sum(speeds)):
                self._h = h
            return
        self._pending = (t_ns, measured_a, rotors_ns, h, model + comm_a, sum(speeds), pack_v)

    def _accelerating(
        self, accels: Sequence[float], spinning: Sequence[bool], measured_a: float
    ) -> bool:
        """The rotors' inertial current (J dv/dt / kappa_T, dv/dt a low-pass that lags the
        current) is more than ``INERTIAL_REL`` of the current: the report says more about
        that lag than about the steady model."""
        j = self.current.x[INERTIA_INDEX]
        inertial = j * sum(abs(a) for a, on in zip(accels, spinning, strict=True) if on)
        return inertial > max(INERTIAL_REL * abs(measured_a), 0.2)

    def resolve_current(
        self,
        t_ns: int,
        speeds: Sequence[float],
        accels: Sequence[float],
        spinning: Sequence[bool],
        comm_a: float,
    ) -> None:
        """The rotor sample after a held report: interpolate, then update the filter. A
        report across a change of more than ``TRANSIENT_REL`` in the rotor speeds is left
        out (the interpolation is not the load then)."""
        held = self._pending
        if held is None or t_ns < held[0]:
            return
        self._pending = None
        t_r, measured, t1, h1, m1, sum1, pack_v = held
        sum2 = sum(speeds)
        if (
            abs(sum2 - sum1) > TRANSIENT_REL * max(sum1, sum2, 1.0)
            or t_ns - t1 > MAX_GAP_NS
            or self._accelerating(accels, spinning, measured)
        ):
            self.transients += 1
            return
        h2, m2 = self.current.design(speeds, accels, spinning, pack_v)
        w = (t_r - t1) / (t_ns - t1) if t_ns > t1 else 1.0
        h = h1 + w * (h2 - h1)
        model = m1 + w * (m2 + comm_a - m1)
        if self.current.update(t_r, measured, h, model, sum1 + w * (sum2 - sum1)):
            self._h = h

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
        moved = False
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
            v = self.current.vehicle() if self.current.updates else self.base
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
