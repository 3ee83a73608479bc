"""Where a flight's energy went: time, energy and charge per flight phase (hover, cruise,
climb, descent) over the airborne time, as a sink of the one ingest loop.

The tally reads the samples as they arrive (``copy_input``: the loop hands it every item
before the monitor), so it adds nothing to the monitor's per-prediction path: per sample, a
type lookup and, for positions and battery reports, a few float operations. Each instant is
classified by the vehicle's own motion, held from one position sample to the next (the
log's LOCAL_POSITION_NED, else GLOBAL_POSITION_INT: velocities ENU), by
:func:`uav_energy.estimator.phases.phase_of` (hover, cruise, climb, descent).

Airborne means armed (HEARTBEAT's SAFETY_ARMED flag) and not resting on the ground. A still
stretch (hover by the thresholds) is held back until it ends: it was on the ground when it
ended in a disarm, or when it sat within :data:`GROUND_BAND_M` of where the vehicle armed; it
was a hover when the vehicle moved on from it at another height, or the log ended on it.
Without a heartbeat the whole log is taken as armed; without position, the armed time is
the airborne time (the ground cannot be told from the air) and there are no phases.

Measured energy and charge are the vehicle's own battery reports, interpolated linearly
from one report to the next (the trapezoid rule: the held value of a zero-order hold
credits a phase with the current of the one before it, up to a report period into it;
held after the last report): the sum over the packs of current x voltage
(BATTERY_STATUS of each pack; SYS_STATUS when the log has no BATTERY_STATUS). The model's
charge beside it is the monitor's consumed-charge figure, shared out over the phases by the
time spent in each between two predictions; its energy is that charge at the measured
pack voltage (the pack's nominal voltage where none was measured).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from uav_energy.estimator.phases import PHASES, FlightTally, PhaseFigures, phase_of
from uav_energy.samples import (
    BatterySample,
    HeartbeatSample,
    ParamSample,
    PositionSample,
    RotorSample,
)

if TYPE_CHECKING:
    from uav_energy.estimator.estimate import Estimate
    from uav_energy.sources.replay import ReplayItem

GROUND_BAND_M = 0.5
"""A still stretch this close (m) to the height where the vehicle armed is on the ground."""
MAV_TYPE_GCS = 6
MAV_AUTOPILOT_INVALID = 8
SAFETY_ARMED = 128
NS = 1_000_000_000
_LOCAL = "LOCAL_POSITION_NED"


class _Bucket:
    """Sums over the instants of one phase (or of a still stretch held back)."""

    __slots__ = (
        "charge_as",
        "charge_s",
        "distance_m",
        "energy_j",
        "energy_s",
        "model_as",
        "model_j",
        "since_s",
        "time_s",
    )

    def __init__(self) -> None:
        self.time_s = self.charge_as = self.charge_s = self.energy_j = self.energy_s = 0.0
        self.distance_m = self.model_as = self.model_j = self.since_s = 0.0

    def add(self, other: _Bucket) -> None:
        for name in self.__slots__:
            setattr(self, name, getattr(self, name) + getattr(other, name))


class PhaseTally:
    """The sink (see the module). ``nominal_voltage_v``: the pack voltage for the model's
    energy where the log measures none; ``system_id``: the vehicle's (None: the first
    system heard that is no ground station, as the monitor picks it); ``params``: the
    parameter names to keep (the vehicle's description)."""

    copy_input = True

    def __init__(
        self,
        nominal_voltage_v: float,
        system_id: int | None = None,
        params: frozenset[str] = frozenset(),
    ) -> None:
        self.nominal_voltage_v = nominal_voltage_v
        self.system_id = system_id
        self._wanted_params = params
        self.params: dict[str, float] = {}
        self.buckets = {p: _Bucket() for p in PHASES}
        self.still = _Bucket()
        self.unplaced = _Bucket()
        """Armed with no position yet: airborne time that has no phase."""
        self._all = (*self.buckets.values(), self.still, self.unplaced)
        self._t: int | None = None
        self._phase: str | None = None
        self._vh = 0.0
        self._height: float | None = None
        self._source: str | None = None
        self._still_height: float | None = None
        self._ground_height: float | None = None
        self._armed: bool | None = None
        self._ever_airborne = False
        self._packs: dict[int, tuple[float, float]] = {}
        self._current: float | None = None
        self._power: float | None = None
        self._report_ns: int | None = None
        self._segments: list[list[Any]] = []
        """(bucket, start, end) since the last battery report, measured at the next."""
        self._volts: float | None = None
        self._since_total_s = 0.0
        self._model_last: float | None = None
        self.vehicle_type: int | None = None
        self.esc_channels = 0
        self.max_voltage_v: float | None = None
        self.positions = 0
        self._handlers: dict[type, Any] = {
            PositionSample: self._on_position,
            BatterySample: self._on_battery,
            HeartbeatSample: self._on_heartbeat,
            ParamSample: self._on_param,
            RotorSample: self._on_rotors,
        }

    # --- the sink protocol -------------------------------------------------------------
    def write_input(self, item: ReplayItem) -> None:
        handlers = self._handlers
        for s in item.samples:
            h = handlers.get(type(s))
            if h is not None:
                if s.system_id != self.system_id and not self._adopt(s):
                    continue
                h(s)

    def write(self, estimate: Estimate) -> None:
        """The monitor's consumed charge since the last prediction, shared out over the
        phases by the time spent in each."""
        p = estimate.prediction
        self._advance(p.time_ns)
        consumed = p.consumed_model_as
        last, self._model_last = self._model_last, consumed
        total = self._since_total_s
        self._since_total_s = 0.0
        if last is None or total <= 0 or not math.isfinite(consumed):
            for b in self._all:
                b.since_s = 0.0
            return
        delta = consumed - last
        volts = self._volts if self._volts is not None else self.nominal_voltage_v
        for b in self._all:
            if b.since_s:
                share = delta * b.since_s / total
                b.model_as += share
                b.model_j += share * volts
                b.since_s = 0.0

    # --- samples -----------------------------------------------------------------------
    def _adopt(self, s: Any) -> bool:
        """The vehicle's system id from its first sample (a ground station's heartbeat
        does not count), as the monitor adopts it."""
        if self.system_id is not None:
            return False
        if type(s) is HeartbeatSample and s.vehicle_type == MAV_TYPE_GCS:
            return False
        self.system_id = s.system_id
        return True

    def _on_position(self, s: PositionSample) -> None:
        v = s.velocity_m_s
        if v is None:
            return
        source = s.source
        if source != self._source:
            if self._source == _LOCAL:
                return  # the local stream, once heard, is the one used
            height = s.position_m[2] if source == _LOCAL and s.position_m else s.rel_alt_m
            if self._source is not None and self._height is not None and math.isfinite(height):
                shift = height - self._height  # the local origin's height against home's
                if self._ground_height is not None:
                    self._ground_height += shift
                if self._still_height is not None:
                    self._still_height += shift
            self._source = source
        vx, vy, vz = v
        if not (math.isfinite(vx) and math.isfinite(vy) and math.isfinite(vz)):
            return
        self._advance(s.time_ns)
        self.positions += 1
        h = s.position_m[2] if source == _LOCAL and s.position_m else s.rel_alt_m
        self._height = h if math.isfinite(h) else self._height
        self._vh = math.hypot(vx, vy)
        phase = phase_of(self._vh, vz)
        if phase != "hover" and self._phase == "hover":
            self._end_still(disarmed=False)
        if phase == "hover" and self._phase != "hover":
            self._still_height = self._height
        self._phase = phase

    def _on_battery(self, s: BatterySample) -> None:
        bid = s.battery_id
        if bid < 0 and any(k >= 0 for k in self._packs):
            return  # SYS_STATUS repeats a pack the BATTERY_STATUS reports give
        t = s.time_ns
        self._advance(t)
        if bid >= 0:
            self._packs.pop(-1, None)
        self._packs[bid] = (s.current_a, s.voltage_v)
        current = power = 0.0
        have_i = have_p = False
        volts = []
        for i, u in self._packs.values():
            if math.isfinite(i):
                current += i
                have_i = True
                if math.isfinite(u) and u > 0:
                    power += i * u
                    have_p = True
            if math.isfinite(u) and u > 0:
                volts.append(u)
        self._settle(t, current if have_i else None, power if have_p else None)
        if have_p and current > 0.5:
            self._volts = power / current  # the voltage the draw came at
        elif volts:
            self._volts = sum(volts) / len(volts)
        if volts and (self.max_voltage_v is None or max(volts) > self.max_voltage_v):
            self.max_voltage_v = max(volts)

    def _on_heartbeat(self, s: HeartbeatSample) -> None:
        if s.autopilot == MAV_AUTOPILOT_INVALID:
            return  # a camera's, a gimbal's, a companion computer's: not the autopilot's
        self._advance(s.time_ns)
        if self.vehicle_type is None:
            self.vehicle_type = s.vehicle_type
        armed = bool(s.base_mode & SAFETY_ARMED)
        was = self._armed
        self._armed = armed
        if armed and was is False:
            self._ground_height = self._height  # it arms on the ground
            self._still_height = self._height
        elif not armed and was is not False:
            if was and self._phase == "hover":
                self._end_still(disarmed=True)
            self._ground_height = self._height  # it is disarmed on the ground

    def _on_param(self, s: ParamSample) -> None:
        if s.name in self._wanted_params:
            self.params[s.name] = s.value

    def _on_rotors(self, s: RotorSample) -> None:
        speeds = s.speeds_rad_s
        if s.first_index + len(speeds) <= self.esc_channels:
            return
        for k, w in enumerate(speeds):
            if w > 0:  # NaN is not
                self.esc_channels = max(self.esc_channels, s.first_index + k + 1)

    # --- the tally ---------------------------------------------------------------------
    def _advance(self, t_ns: int) -> None:
        """Everything held (phase, speed, current, power) over the time since the last
        sample, into the bucket of the instant."""
        last = self._t
        if last is not None and t_ns <= last:
            return
        self._t = t_ns
        if last is None:
            return
        dt = (t_ns - last) / NS
        self._since_total_s += dt
        if self._armed is False:
            return
        phase = self._phase
        if phase is None:
            b = self.unplaced
        elif phase == "hover":
            b = self.still
        else:
            b = self.buckets[phase]
            self._ever_airborne = True
        b.time_s += dt
        b.since_s += dt
        b.distance_m += self._vh * dt
        if self._report_ns is not None:
            self._segments.append([b, last, t_ns])  # measured at the next report

    def _settle(self, t_ns: int, current: float | None, power: float | None) -> None:
        """A battery report at ``t_ns``: the segments since the last report get the current
        and power interpolated linearly between the two (the trapezoid rule; a figure the
        new report lacks is held from the last)."""
        t0, i0, p0 = self._report_ns, self._current, self._power
        i1 = i0 if current is None else current
        p1 = p0 if power is None else power
        span = 0 if t0 is None else t_ns - t0
        for b, a, z in self._segments:
            dt = (z - a) / NS
            f = 0.5 * (a + z - 2 * t0) / span if span > 0 else 1.0  # type: ignore[operator]
            if i0 is not None and i1 is not None:
                b.charge_as += (i0 + (i1 - i0) * f) * dt
                b.charge_s += dt
            if p0 is not None and p1 is not None:
                b.energy_j += (p0 + (p1 - p0) * f) * dt
                b.energy_s += dt
        self._segments.clear()
        self._report_ns, self._current, self._power = t_ns, current, power

    def _end_still(self, *, disarmed: bool) -> None:
        """A still stretch ends: on the ground (a disarm ends it, or it sat where the
        vehicle armed), else a hover."""
        h, g = self._still_height, self._ground_height
        on_ground = disarmed or (h is not None and g is not None and abs(h - g) < GROUND_BAND_M)
        old, hover = self.still, self.buckets["hover"]
        if not on_ground:
            hover.add(old)
            self._ever_airborne = True
        segments = self._segments  # not yet measured: they go where the stretch went
        self._segments[:] = [
            [hover, a, z] if b is old else [b, a, z]
            for b, a, z in segments
            if b is not old or not on_ground
        ]
        self.still = _Bucket()
        self._all = (*self.buckets.values(), self.still, self.unplaced)

    def result(self) -> FlightTally:
        """The tally at the end of the log (a still stretch the log ends on: a hover)."""
        self._settle(self._t or 0, None, None)  # after the last report: held
        if self.still.time_s:
            self._end_still(disarmed=False)
        phased = self.positions > 0
        parts = [*self.buckets.values(), self.unplaced]
        airborne_s = sum(b.time_s for b in parts)
        charge_s = sum(b.charge_s for b in parts)
        energy_s = sum(b.energy_s for b in parts)
        if self._armed is None:
            basis = "no HEARTBEAT in the log: the whole log is taken as armed"
        elif not phased:
            basis = (
                "the armed time: the log has no position, so the time armed on the ground "
                "cannot be told from the air and is included"
            )
        else:
            basis = (
                "armed and not resting on the ground (position: still stretches that end "
                "in a disarm or sit where the vehicle armed are on the ground)"
            )
        return FlightTally(
            phases={p: _figures(b) for p, b in self.buckets.items()} if phased else None,
            airborne_s=airborne_s,
            airborne_from=basis,
            distance_m=sum(b.distance_m for b in parts) if phased else None,
            energy_j=sum(b.energy_j for b in parts) if energy_s else None,
            charge_as=sum(b.charge_as for b in parts) if charge_s else None,
            model_energy_j=sum(b.model_j for b in parts),
            model_charge_as=sum(b.model_as for b in parts),
            measured_s=charge_s,
            ended_landed=self._armed is False and airborne_s > 0 and self._ever_airborne,
            why_no_phases="" if phased else _no_position_reason(),
            system_id=self.system_id,
            vehicle_type=self.vehicle_type,
            params=dict(self.params),
            esc_channels=self.esc_channels,
            max_voltage_v=self.max_voltage_v,
        )


def _figures(b: _Bucket) -> PhaseFigures:
    return PhaseFigures(
        time_s=b.time_s,
        energy_j=b.energy_j if b.energy_s else None,
        charge_as=b.charge_as if b.charge_s else None,
        mean_current_a=b.charge_as / b.charge_s if b.charge_s else None,
        mean_power_w=b.energy_j / b.energy_s if b.energy_s else None,
        model_energy_j=b.model_j,
        model_charge_as=b.model_as,
    )


def _no_position_reason() -> str:
    return (
        "the log has no position with velocity (LOCAL_POSITION_NED, GLOBAL_POSITION_INT; "
        "DataFlash POS/GPS, ULog vehicle_local_position): the phases need the vehicle's motion"
    )
