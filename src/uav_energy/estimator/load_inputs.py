"""The load ladder's inputs: which rung drives the load (:mod:`.load_source`), and the rungs
below the ESC rpm that the monitor turns into rotor samples or into the load itself.

The motor commands (duty x battery voltage: :mod:`.command_speeds`) and the accelerometer's
thrust become rotor samples of their rung; current only, the measured battery current is the
load (zero-order hold), a gap in its reports closed at the load its counter rose by. A mixin
of :class:`~uav_energy.estimator.monitor.EnergyMonitor`: the monitor's state is its own, and
the per-sample path (``_on_rotors``) calls :meth:`LoadInputs._take_rung` as a plain method.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from uav_energy.estimator import load_source as rung
from uav_energy.estimator.pack_reports import COUNTER_SLACK_AS, MAX_PLAUSIBLE_A
from uav_energy.model import hover
from uav_energy.model.load import discharge_current_a, hover_battery_current_a
from uav_energy.samples import BatterySample, ImuSample, MotorCommandSample, RotorSample

if TYPE_CHECKING:
    from uav_energy.estimator.command_speeds import CommandSpeeds
    from uav_energy.estimator.config import MonitorConfig
    from uav_energy.estimator.phase_currents import PhaseCurrents
    from uav_energy.estimator.stats import Ema
    from uav_energy.model.params import VehicleParams
    from uav_energy.samples import HeartbeatSample

NS = 1_000_000_000
DERIVED_RUNGS = {"commands": rung.COMMANDS, "thrust": rung.THRUST}
"""Rotor samples the monitor made itself, by the rung they came from."""
ARMED_STATES = rung.ARMED_STATES
THRUST_TAU_S = 0.25
"""The accelerometer's thrust is averaged over about this (vibration)."""


class LoadInputs:
    """The rungs' bookkeeping and the inputs below the ESC rpm (a mixin of the monitor)."""

    if TYPE_CHECKING:
        config: MonitorConfig
        vehicle: VehicleParams
        commands: CommandSpeeds
        heartbeat: HeartbeatSample | None
        measured: BatterySample | None
        load: Ema
        thrust: Ema
        phase_currents: PhaseCurrents
        load_source: str
        discharge_a: float
        empty: bool
        _rung_seen_ns: dict[str, int]
        _last_imu_ns: int | None
        _last_integration_ns: int | None
        _last_current_ns: int | None
        _last_current: tuple[int, float, float]

        def _integrate_to(self, t_ns: int) -> None: ...
        def _advance_packs(self, load_a: float, dt: float) -> None: ...
        def _on_rotors(self, s: RotorSample) -> None: ...
        def model_pack_voltage_v(self) -> float | None: ...
        def hover_speed_rad_s(self) -> float: ...

    def _take_rung(self, source: str, t_ns: int) -> bool:
        """Whether a sample of rung ``source`` drives the load now: the user allows it, and
        no better rung is fresh (ESC rpm while it flows, then the commands, then the
        measured current)."""
        if not rung.allowed(self.config.rotor_source, source):
            return False
        self._rung_seen_ns[source] = t_ns
        current = self.load_source
        if current != source and rung.better(current, source) and not self._rung_stale(t_ns):
            return False
        self.load_source = source
        return True

    def _on_commands(self, s: MotorCommandSample) -> None:
        """Motor commands: rotor speeds at duty x battery voltage (the measured one, else
        the pack's nominal), then as any rotor sample."""
        m = self.measured
        nominal = self.vehicle.battery.nominal_voltage_v
        volts = m.voltage_v if m is not None and m.voltage_v > 0 else nominal  # NaN: nominal
        speeds = self.commands.speeds(s, volts)
        if speeds is not None:
            self._on_rotors(RotorSample(s.time_ns, s.system_id, 0, speeds, source="commands"))

    def _on_imu(self, s: ImuSample) -> None:
        """The thrust rung: while the vehicle says it is armed (its heartbeat's state
        active or worse), the thrust along the body axis is m times the specific force's
        upward part (on the ground the accelerometer reads the ground's push as well, so a
        disarmed vehicle's rotors are at rest); the rotors share it."""
        t = s.time_ns
        if rung.better(self.load_source, rung.THRUST) and not self._rung_stale(t):
            return  # a better rung flows: the thrust is not needed
        hb = self.heartbeat
        armed = hb is not None and hb.system_status in ARMED_STATES
        af = self.vehicle.airframe
        dt = 0.0 if self._last_imu_ns is None else (t - self._last_imu_ns) / NS
        self._last_imu_ns = t
        self.thrust.update(af.mass_kg * max(-s.specific_force_m_s2[2], 0.0) if armed else 0.0, dt)
        v = hover.rotor_speed_for_thrust_rad_s(af, self.thrust.value) if armed else 0.0
        self._on_rotors(RotorSample(t, s.system_id, 0, (v,) * 4, source="thrust"))

    def _rung_stale(self, t_ns: int) -> bool:
        """Whether the rung in use has gone stale by ``t_ns``."""
        seen = self._rung_seen_ns.get(self.load_source)
        limit = self.config.stale_after_s.get("rotors", 1.0)
        return seen is None or (t_ns - seen) / NS > limit

    def _drive_by_current(self, s: BatterySample) -> None:
        """Current only: the measured current is the load from now until the next report
        (zero-order hold, as the rotors' load is). A gap in the reports longer than the
        battery's stale threshold was left open by :meth:`_integrate_to`; it is closed at
        the load the pack's counter rose by (else the mean of the currents at its ends)."""
        self._integrate_to(s.time_ns)
        start = self._last_integration_ns
        if start is not None and s.time_ns > start and not self.empty:
            self._advance_packs(self._gap_load_a(s, start), (s.time_ns - start) / NS)
            self._last_integration_ns = s.time_ns
        self._last_current_ns = s.time_ns
        self._last_current = (s.time_ns, s.current_a, s.consumed_as)
        self.discharge_a = 0.0 if self.empty else min(s.current_a, MAX_PLAUSIBLE_A)
        self.phase_currents.observe_current(s.time_ns, self.discharge_a)

    def _gap_load_a(self, s: BatterySample, start_ns: int) -> float:
        """The load over a gap from ``start_ns`` (the stale threshold after the last report)
        to the report ``s``: the counter's rise less what the held current drew, when the
        rise is one the currents can explain."""
        t0, i0, q0 = self._last_current
        gap_s = (s.time_ns - start_ns) / NS
        mean = max(0.5 * (i0 + s.current_a), 0.0)
        if not (math.isfinite(q0) and math.isfinite(s.consumed_as)) or gap_s <= 0:
            return mean
        rise = s.consumed_as - q0 - i0 * (start_ns - t0) / NS
        limit = 2.0 * max(abs(i0), abs(s.current_a), 1.0) * gap_s + COUNTER_SLACK_AS
        if not 0.0 <= rise <= limit:
            return mean
        return min(rise / gap_s, MAX_PLAUSIBLE_A)

    def current_scale(self) -> float:
        """What the model's currents are multiplied by to price the mission: 1 while rotor
        speeds drive the model; current only, the averaged measured load over the model's
        hover current (the model's phase currents, scaled to what this vehicle draws)."""
        if self.load_source != rung.CURRENT_ONLY or not self.load.count:
            return 1.0
        v_h = self.hover_speed_rad_s()
        if not math.isfinite(v_h):
            return 1.0
        c = self.config
        if c.current_mode == "power_balance":
            # the model's hover power at the voltage the measured current flows at (the
            # scaled costs are drawn at the packs' voltages: model.power_balance)
            m = self.measured
            volts = m.voltage_v if m is not None and m.voltage_v > 0 else None  # NaN: model
            volts = volts or self.model_pack_voltage_v()
            i_hover = float(
                discharge_current_a(self.vehicle, [v_h] * 4, 0.0, 0.0, c.current_mode, volts)
            )
        else:
            i_hover = hover_battery_current_a(self.vehicle, v_h, c.current_mode, 0.0)
        if not i_hover > 0.0 or not self.load.value > 0.0:
            return 1.0
        return self.load.value / i_hover
