"""The online energy monitor: one sample at a time, constant work per sample.

Per rotor sample: the speeds (mechanical rad/s) and a low-pass dv/dt give each motor's
current, voltage and power (``model.motor``), the battery current in the chosen mode
(``model.load``), the DLC harvest from the distance to the source (``model.dlc``); the packs
(``model.pack``/``kibam``) are advanced in closed form over the interval since the previous
sample at the previous load (zero-order hold), handing over when a pack empties.

Predictions are made every ``prediction_period_s`` of source time (:mod:`.forecast` prices
the remaining mission, the return and the DLC needs); the remaining mission is re-priced
every ``mission_period_s`` (and when the target changes) and aged in between.
"""

from __future__ import annotations

import math
from dataclasses import replace
from types import MappingProxyType

import numpy as np

from uav_energy.errors import InfeasibleError
from uav_energy.estimator import load_source as rung
from uav_energy.estimator.adaptation import Adaptation, ModelFit
from uav_energy.estimator.command_speeds import CommandSpeeds
from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.estimate import Estimate, MonitorContext
from uav_energy.estimator.forecast import Forecaster
from uav_energy.estimator.load_spread import LoadSpread
from uav_energy.estimator.prediction import (
    Alert,
    Counters,
    MotorState,
    PackWells,
    Prediction,
    energy_status,
)
from uav_energy.estimator.reserve import Reserve
from uav_energy.estimator.route import RouteTracker
from uav_energy.estimator.stats import Ema, ErrorStats
from uav_energy.model import dlc, hover
from uav_energy.model.kibam import KibamState
from uav_energy.model.load import (
    battery_current_from_rotors_a,
    charge_current_a,
    comm_current_a,
    hover_battery_current_a,
)
from uav_energy.model.motor import coefficients, operating_points
from uav_energy.model.pack import (
    Pack,
    PackBank,
    PackCells,
    PackRole,
    advance_flight,
)
from uav_energy.samples import (
    BatterySample,
    HeartbeatSample,
    HomeSample,
    ImuSample,
    MissionItemSample,
    MissionListSample,
    MissionProgressSample,
    MotorCommandSample,
    ParamSample,
    PositionSample,
    RotorSample,
    Sample,
    WindSample,
)

NS = 1_000_000_000
MAV_TYPE_GCS = 6
HARVEST_TAU_S = 300.0
PACKS_SETTLE_S = 10.0
MAX_PLAUSIBLE_A = 500.0
COUNTER_SLACK_AS = 36.0
"""A counter's rise within this of what the current explains is a rise (10 mAh: resolution
and timing)."""
MODEL_PERIOD_NS = NS
DERIVED_RUNGS = {"commands": rung.COMMANDS, "thrust": rung.THRUST}
"""Rotor samples the monitor made itself, by the rung they came from."""
ARMED_STATES = (4, 5, 6)
"""MAV_STATE_ACTIVE, CRITICAL, EMERGENCY: the vehicle is armed (its motors may lift)."""
THRUST_TAU_S = 0.25
"""The accelerometer's thrust is averaged over about this (vibration)."""
VEHICLE_LOW_STATES = {2: "low", 3: "critical", 4: "emergency"}
"""MAV_BATTERY_CHARGE_STATE levels that are the vehicle's own low-battery failsafe."""
FRESH_ROTORS_NS = NS // 2
"""A battery current is compared with rotor speeds at most this old."""


class EnergyMonitor:
    def __init__(self, config: MonitorConfig | None = None) -> None:
        self.config = c = config or MonitorConfig()
        self.vehicle = c.vehicle
        self.coeffs = coefficients(c.vehicle.motor)
        count = c.pack_count or c.vehicle.pack_count
        self.bank = PackBank.full(c.vehicle.battery, count, charging=count > 1)
        self.system_id = c.system_id
        self.counters = Counters()
        self.route = RouteTracker(c.mission)
        n = 4
        # plain lists of floats: four rotors are cheaper in Python than in numpy
        self.speeds = [math.nan] * n
        self.accels = [0.0] * n
        self.currents = [0.0] * n
        self.voltages = [0.0] * n
        self._prev_speeds = [0.0] * n
        self._spinning = [False] * n
        self.measured_esc_currents = [math.nan] * n
        self.discharge_a = 0.0
        self.charge_a = 0.0
        self.harvest_w = 0.0
        self.dlc_distance_m: float | None = None
        self.load = Ema(c.load_tau_s)
        self.harvest = Ema(HARVEST_TAU_S)
        self.rpm_noise = Ema(5.0)
        self.current_error = ErrorStats()
        self.position: tuple[float, float, float] | None = None
        self.wind_velocity = np.zeros(3)
        self.first_ns: int | None = None
        self.now_ns: int | None = None
        self._last_rotor_ns: int | None = None
        self._last_integration_ns: int | None = None
        self.last_seen_ns: dict[str, int] = {}
        self.consumed_model_as = 0.0
        self._measured_consumed0: float | None = None
        self.measured: BatterySample | None = None
        self._next_prediction_ns: int | None = None
        self.forecaster = Forecaster(self._alert)
        self.alerts: list[Alert] = []
        self._alerts_emitted = 0
        self._stale_after = MappingProxyType(dict(c.stale_after_s))
        self._alert_kinds: set[str] = set()
        self.latest: Prediction | None = None
        self.heartbeat: HeartbeatSample | None = None
        self.empty = False
        self._has_local = False
        self._hover_cache: tuple[object, tuple[float, ...], float] | None = None
        self._force_cache: tuple[object, tuple[float, ...], np.ndarray] | None = None
        self.adaptation = Adaptation(c.vehicle, c.current_mode, count, c.adapt)
        self._next_rebuild_ns: int | None = None
        self._pack_counter: dict[int, tuple[float, int, float]] = {}
        self._consumed_rise_as = 0.0
        self._battery_status_seen = False
        self._measured_charge_a = 0.0
        self._first_pack_report_ns: int | None = None
        self._pack_count_settled = False
        self._pack_ids: set[int] = set()
        self._dropped_packs: tuple[Pack, ...] = ()
        self._pack_note = ""
        self._model_sent: tuple[int, int] | None = None
        self._next_model_ns = 0
        self.commands = CommandSpeeds(c.vehicle.motor)
        self.reserve = Reserve(c.reserve_fraction)
        self.load_spread = LoadSpread()
        self.thrust = Ema(THRUST_TAU_S)
        self._last_imu_ns: int | None = None
        self.load_source = rung.NONE
        """The rung of the load now (:mod:`.load_source`)."""
        self._rung_seen_ns: dict[str, int] = {}
        self._gap_drawn_as = 0.0
        """Charged across a rotor-data gap at the averaged load since the last report."""
        self._flying_counter: tuple[float, float, int] | None = None
        """The flying pack's last counter report: (A s, the model's consumed then, time)."""
        self.vehicle_low_s: float | None = None
        """When the vehicle first reported its battery low or worse (s since the start)."""
        self._last_current_ns: int | None = None
        self._last_current = (0, 0.0, math.nan)
        """The last measured current that drove the packs (current only): (time, A, the
        counter in A s)."""

    @property
    def reserve_as(self) -> float:
        """The reserve in A s: its fraction of what one pack gives (learnt, else the
        profile's)."""
        b = self.vehicle.battery
        return self.reserve.reserve_as(b.splitting_factor, b.capacity_as)

    @property
    def return_now(self) -> bool:
        """Latched once the return margin went negative (the forecaster's latch)."""
        return self.forecaster.return_now

    @property
    def bank(self) -> PackBank:
        """The packs now (a value: stepping the monitor does not change a bank read before)."""
        return self._cells.bank()

    @bank.setter
    def bank(self, bank: PackBank) -> None:
        self._cells = PackCells(bank)

    @property
    def cells(self) -> PackCells:
        """The packs' wells as the floats the monitor steps (read them; set :attr:`bank`)."""
        return self._cells

    # --- forces ---------------------------------------------------------------------------
    def external_force_n(self) -> np.ndarray:
        """The external force on the vehicle (N, read-only): the configured one, else the
        mission's, else from the wind seen (or the mission's wind force while none is).
        Computed again only when the mission or the wind changes."""
        mission, wind_now = self.route.mission, tuple(self.wind_velocity)
        cached = self._force_cache
        if cached is not None and cached[0] is mission and cached[1] == wind_now:
            return cached[2]
        c = self.config
        if c.external_force_n is not None:
            force = np.array(c.external_force_n, dtype=float)
        elif mission is not None and mission.external_force_n is not None:
            force = np.array(mission.external_force_n, dtype=float)
        else:
            wind = hover.wind_force_from_speed_n(self.vehicle.airframe, self.wind_velocity)
            if mission is not None and not np.any(self.wind_velocity):
                wind = np.asarray(mission.wind_force_n, dtype=float)
            force = hover.external_force_n(self.vehicle.airframe, wind)
        force.flags.writeable = False
        self._force_cache = (mission, wind_now, force)
        return force

    def hover_speed_rad_s(self) -> float:
        """v_h under the current external force (recomputed when the wind or the mission
        changes, not with every prediction)."""
        mission, wind = self.route.mission, tuple(self.wind_velocity)
        cached = self._hover_cache
        if cached is not None and cached[0] is mission and cached[1] == wind:
            return cached[2]
        try:
            v_h = float(
                hover.hover_rotor_speed_rad_s(self.vehicle.airframe, self.external_force_n())
            )
        except InfeasibleError:
            v_h = math.nan
        self._hover_cache = (mission, wind, v_h)
        return v_h

    # --- ingest ---------------------------------------------------------------------------
    def update(self, sample: Sample) -> Estimate | None:
        """Ingest one sample; returns an :class:`Estimate` when a prediction is due (else
        None)."""
        sid = sample.system_id
        if self.system_id is None:
            if isinstance(sample, HeartbeatSample) and sample.vehicle_type == MAV_TYPE_GCS:
                return None
            self.system_id = sid
        if sid != self.system_id:
            counters = self.counters
            counters.foreign_system += 1
            counters.other_systems[sid] = counters.other_systems.get(sid, 0) + 1
            return None
        t = sample.time_ns
        if self.now_ns is not None and t < self.now_ns - NS // 100:
            self.counters.time_backwards += 1
            self.counters.note(f"{type(sample).__name__}: time went backwards")
            return None
        self.counters.samples += 1
        if self.first_ns is None:
            self.first_ns = t
        self.now_ns = max(t, self.now_ns or t)
        if isinstance(sample, RotorSample):
            self._on_rotors(sample)
        elif isinstance(sample, BatterySample):
            self._on_battery(sample)
        elif isinstance(sample, PositionSample):
            self._on_position(sample)
        elif isinstance(sample, WindSample):
            self.wind_velocity = np.asarray(sample.velocity_m_s, dtype=float)
            self.last_seen_ns["wind"] = t
        elif isinstance(sample, HomeSample):
            self.route.set_home(sample.lat_deg, sample.lon_deg, sample.alt_amsl_m)
        elif isinstance(sample, MissionItemSample):
            self.counters.mission_items += 1
            self.route.add_item(sample.item, sample.count)
        elif isinstance(sample, MissionListSample):
            self.route.set_items(list(sample.items))
        elif isinstance(sample, MissionProgressSample):
            self.route.progress(sample.current_seq, sample.reached_seq, t, sample.total)
        elif isinstance(sample, HeartbeatSample):
            self.heartbeat = sample
            self.last_seen_ns["heartbeat"] = t
        elif isinstance(sample, MotorCommandSample):
            self._on_commands(sample)
        elif isinstance(sample, ImuSample):
            self._on_imu(sample)
        elif isinstance(sample, ParamSample):
            self.commands.observe_param(sample.name, sample.value)
            self.reserve.observe_param(sample.name, sample.value)
            if self.adaptation.observe_param(sample.name, sample.value):
                self._integrate_to(t)
                self._apply_pack(0)
        return self.tick(self.now_ns)

    def _integrate_to(self, t_ns: int) -> None:
        """Advance the packs to ``t_ns`` at the load computed at the previous sample.

        Across a gap in the rotor data (longer than the rotors' stale threshold: a dropout)
        the instantaneous load of the last sample says little about the gap; the averaged
        load (``load_tau_s``) is held instead from the threshold on. The threshold counts
        from the last rotor sample, however finely the gap is cut by other samples and by
        idle prediction ticks."""
        start = self._last_integration_ns
        if start is None:
            self._last_integration_ns = t_ns
            return
        if t_ns <= start:
            return
        self._last_integration_ns = t_ns
        if self.empty:
            return
        stale_from = self._load_stale_from()
        if stale_from is None or t_ns <= stale_from:
            self._advance_packs(self.discharge_a, (t_ns - start) / NS)
            return
        if stale_from > start:
            self._advance_packs(self.discharge_a, (stale_from - start) / NS)
            start = stale_from
        if self.load_source == rung.CURRENT_ONLY:
            # the gap waits for the next report: its counter says what the gap drew
            self._last_integration_ns = start
            return
        if not self.empty:
            load = max(self.load.value, 0.0)
            self._advance_packs(load, (t_ns - start) / NS)
            self._gap_drawn_as += load * (t_ns - start) / NS  # the next counter corrects it

    def _load_stale_from(self) -> int | None:
        """When the load's own input (the rotors, or the measured current when it drives the
        packs) goes stale; None before any."""
        if not self.load.count:
            return None
        if self.load_source == rung.CURRENT_ONLY:
            last, kind = self._last_current_ns, "battery"
        else:
            last, kind = self._last_rotor_ns, "rotors"
        if last is None:
            return None
        return last + int(self.config.stale_after_s.get(kind, 1.0) * NS)

    def _advance_packs(self, load_a: float, dt: float) -> None:
        """Advance the packs at ``load_a`` for ``dt``; the averaged load is the time average
        of exactly this, the current the packs were charged with (a sample after a gap
        weighs its own interval, not the gap)."""
        self.load.update(load_a, dt)
        self.harvest.update(self.charge_a, dt)
        if self._cells.step_unless_empty(load_a, self.charge_a, dt):
            self.consumed_model_as += load_a * dt  # the common case: no pack emptied
            return
        self.bank, events = advance_flight(self.bank, load_a, self.charge_a, dt)
        powered = dt
        for ev in events:
            if ev.kind == "empty":
                self.empty = True
                powered = ev.offset_s
                self._alert("empty", "critical", "available charge exhausted: the pack is empty")
            else:
                self._alert(
                    f"swap{ev.pack_index}",
                    "warning",
                    f"pack {ev.pack_index + 1} now powers the flight",
                )
        self.consumed_model_as += load_a * powered

    def _take_rung(self, source: str, t_ns: int) -> bool:
        """Whether a sample of rung ``source`` drives the load now: the user allows it, and
        no better rung is fresh (ESC rpm while it flows, then the commands, then the
        measured current)."""
        if not rung.allowed(self.config.rotor_source, source):
            return False
        self._rung_seen_ns[source] = t_ns
        current = self.load_source
        if current != source and rung.better(current, source):
            seen = self._rung_seen_ns.get(current)
            limit = self.config.stale_after_s.get("rotors", 1.0)
            if seen is not None and (t_ns - seen) / NS <= limit:
                return False
        self.load_source = source
        return True

    def _on_rotors(self, s: RotorSample) -> None:
        t = s.time_ns
        source = DERIVED_RUNGS.get(s.source, rung.ESC_RPM)
        switched = self.load_source != source
        if not self._take_rung(source, t):
            return
        self._integrate_to(t)
        # speeds of another rung are not the same signal: no dv/dt across the switch
        prev_t = None if switched else self._last_rotor_ns
        if switched:
            self.accels[:] = [0.0] * len(self.accels)
        dt = (t - prev_t) / NS if prev_t is not None else 0.0
        a = dt / (self.config.accel_tau_s + dt) if dt > 0 else 0.0
        speeds, accels = self.speeds, self.accels
        currents = s.currents_a
        jumps = []
        for k, v in enumerate(s.speeds_rad_s):
            i = s.first_index + k
            if i >= len(speeds):
                continue
            if not math.isfinite(v):
                self.counters.unknown_rotor_values += 1
                continue
            old = speeds[i]
            if dt > 0 and math.isfinite(old):
                accels[i] += a * ((v - old) / dt - accels[i])
                jumps.append((v - old) ** 2)
            speeds[i] = v
            if k < len(currents) and math.isfinite(currents[k]):
                self.measured_esc_currents[i] = currents[k]
        self.rpm_noise.update_each(jumps, dt)
        self._last_rotor_ns = t
        self.last_seen_ns["rotors"] = t
        self._recompute_load(dt)
        ad = self.adaptation
        if ad.pending:
            ad.on_rotors(t, self._prev_speeds, self.accels, self._spinning)

    def _on_commands(self, s: MotorCommandSample) -> None:
        """Motor commands: rotor speeds at duty x battery voltage (the measured one, else
        the pack's nominal), then as any rotor sample."""
        m = self.measured
        volts = m.voltage_v if m is not None and m.voltage_v > 0 else math.nan
        if not math.isfinite(volts):
            volts = self.vehicle.battery.nominal_voltage_v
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

    def _recompute_load(self, dt: float) -> None:
        """Per-motor current = steady part at the sampled speed + the inertial part of the
        filtered dv/dt. The inertial part also applies to a rotor that has just stopped
        (it decelerated under drive), so its charge integrates to J dv/kappa_T over any
        stop-start cycle instead of counting only the start."""
        prev = self._prev_speeds
        speeds = [v if v > 0.0 else 0.0 for v in self.speeds]  # NaN (never seen): stopped
        spinning = self._spinning = [v > 0.0 or p > 0.0 for v, p in zip(speeds, prev, strict=True)]
        currents, volts = operating_points(self.vehicle.motor, speeds, self.accels, spinning)
        self.currents[:] = currents
        self.voltages[:] = volts
        prev[:] = speeds
        powers = [c * e for c, e in zip(currents, volts, strict=True)]
        comm = self.route.comm_power_w(self.config)
        pack_v = self.measured.voltage_v if self.measured is not None else None
        if pack_v is not None and not math.isfinite(pack_v):
            pack_v = None
        i_bat = float(
            battery_current_from_rotors_a(
                self.vehicle, self.currents, powers, comm, self.config.current_mode, pack_v
            )
        )
        self.discharge_a = 0.0 if self.empty else i_bat

    def _dlc(self) -> tuple[float, float, float | None]:
        src = self.dlc_source()
        if src is None or self.position is None:
            return self._measured_charge_a, 0.0, None
        h = dlc.harvest_at(
            self.vehicle.dlc,
            self.position,
            src,
            self.vehicle.battery.max_charge_power_w,
            self.dlc_source_power_w(),
        )
        p0 = h.harvested_power_w
        return float(charge_current_a(self.vehicle, p0)), p0, h.distance_m

    def dlc_source(self) -> tuple[float, float, float] | None:
        if self.config.dlc_source_m is not None:
            return self.config.dlc_source_m
        m = self.route.mission
        return None if m is None else m.dlc_source_m

    def dlc_source_power_w(self) -> float | None:
        if self.config.dlc_source_power_w is not None:
            return self.config.dlc_source_power_w
        m = self.route.mission
        return None if m is None else m.dlc_source_power_w

    def _on_battery(self, s: BatterySample) -> None:
        if s.battery_id >= 0:
            self._battery_status_seen = True
            self._pack_ids.add(s.battery_id)
            if self._dropped_packs and s.battery_id >= len(self._cells.y1):
                self._integrate_to(s.time_ns)
                self._restore_packs()
            if self._first_pack_report_ns is None:
                self._first_pack_report_ns = s.time_ns
        elif self._battery_status_seen:
            return  # prefer BATTERY_STATUS (per pack) over SYS_STATUS (the vehicle's)
        pack = max(s.battery_id, 0)
        self._count_consumed(pack, s)
        if self.adaptation.on and pack < len(self._cells.y1):
            self._integrate_to(s.time_ns)  # the report is of the packs at its time
            counter = s.consumed_as
            if not math.isfinite(counter) and len(self._cells.y1) == 1:
                # no coulomb counter: the model's own drawn charge stands in for it, so
                # the remaining % still places the pack
                counter = self.consumed_model_as
            if self.adaptation.observe_pack(pack, s.remaining_fraction, counter):
                self._apply_pack(pack)
        if len(self._cells.y1) > 1:
            if pack != (self._cells.discharging_index or 0):
                self._on_other_pack(pack, s)
                return  # another pack's report (resting or charging)
        elif pack != 0:
            return
        self.measured = s
        self.last_seen_ns["battery"] = s.time_ns
        if self.load_source != rung.CURRENT_ONLY:
            self._correct_gap(s)
        if s.charge_state in VEHICLE_LOW_STATES:
            self._on_vehicle_low(s)
        if not math.isfinite(s.current_a):
            return
        if not self._cells.has_charging and self.charge_a > 0:
            # the flying pack is also the one charged: it measures the net current
            s = replace(s, current_a=s.current_a + self.charge_a)
        rotors_at = self._last_rotor_ns
        if self._take_rung(rung.CURRENT_ONLY, s.time_ns):  # no fresh rotor speeds
            self._drive_by_current(s)
            return
        if rotors_at is None:
            return
        self.current_error.update(self.discharge_a - s.current_a, s.current_a)
        if abs(s.time_ns - rotors_at) <= FRESH_ROTORS_NS and not self.empty:
            self._observe_current(s)

    def _correct_gap(self, s: BatterySample) -> None:
        """A gap in the rotor data was charged at the averaged load (all a live monitor can
        do while it lasts); the flying pack's counter, once it reports again, says what the
        gap drew (a log paused while the vehicle was disarmed drew almost nothing). The
        difference goes back to the pack (from the pack: at most what the gap was charged)."""
        q = s.consumed_as
        if not math.isfinite(q):
            self._flying_counter = None
            self._gap_drawn_as = 0.0
            return
        self._integrate_to(s.time_ns)
        last = self._flying_counter
        self._flying_counter = (q, self.consumed_model_as, s.time_ns)
        gap, self._gap_drawn_as = self._gap_drawn_as, 0.0
        if gap <= 0.0 or last is None:
            return
        q0, m0, t0 = last
        rise = q - q0
        if not 0.0 <= rise <= MAX_PLAUSIBLE_A * (s.time_ns - t0) / NS + COUNTER_SLACK_AS:
            return  # a counter that jumped or was reset says nothing of the gap
        # the counter rules the interval between its two reports that held the gap (the
        # second held at the last sample's load before it, too); a counter above the
        # model's charge adds at most what the gap was charged
        drawn = self.consumed_model_as - m0
        correction = min(max(drawn - rise, -gap), drawn)
        d = self._cells.discharging_index
        if d is None or correction == 0.0:
            return
        packs = list(self.bank.packs)
        p = packs[d]
        full = p.battery.splitting_factor * p.battery.capacity_as
        y1 = min(max(p.state.available_charge_as + correction, 0.0), full)
        packs[d] = Pack(p.battery, KibamState(y1, p.state.bound_charge_as), p.role)
        self.bank = PackBank(tuple(packs))
        given = y1 - p.state.available_charge_as
        self.consumed_model_as -= given
        if self.empty and y1 > 0.0:
            self.empty = False
        self._alert(
            "gap_counter",
            "info",
            f"a gap in the rotor data was charged as the battery's counter says "
            f"({-given:+.0f} A s against the averaged load)",
        )

    def _on_vehicle_low(self, s: BatterySample) -> None:
        """The vehicle's own low-battery level (its failsafe): an alert, and the time kept
        as the truth the predictions to the reserve are judged on."""
        level = VEHICLE_LOW_STATES[s.charge_state]
        if self.vehicle_low_s is None:
            self.vehicle_low_s = self.elapsed_s(s.time_ns)
        p = self.latest
        said = ""
        if p is not None and p.remaining_flight_time_to_reserve_s is not None:
            said = f"; the monitor gave {p.remaining_flight_time_to_reserve_s:.0f} s to the reserve"
        self._alert(
            f"vehicle_{level}",
            "warning" if level == "low" else "critical",
            f"the vehicle reports its battery {level}{said}",
        )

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
        i_hover = hover_battery_current_a(self.vehicle, v_h, c.current_mode, 0.0)
        if not i_hover > 0.0 or not self.load.value > 0.0:
            return 1.0
        return self.load.value / i_hover

    def _on_other_pack(self, pack: int, s: BatterySample) -> None:
        """The charging pack's own current is the harvest when no DLC source is known (the
        model cannot price one): what the vehicle measures, not nothing."""
        if self.dlc_source() is not None or not self.adaptation.on:
            return
        if self._cells.roles[pack] is PackRole.CHARGING and math.isfinite(s.current_a):
            self._integrate_to(s.time_ns)
            self.charge_a = self._measured_charge_a = max(-s.current_a, 0.0)

    def _observe_current(self, s: BatterySample) -> None:
        """The measured current into the current filter's window (its time mean against
        the model's over the same window: :mod:`.current_window`)."""
        pack_v = s.voltage_v if math.isfinite(s.voltage_v) and s.voltage_v > 0 else None
        self.adaptation.observe_current(
            s.time_ns,
            s.current_a,
            self._comm_current_a(pack_v),
            pack_v,
            self._last_rotor_ns or s.time_ns,
            self._prev_speeds,
            self.accels,
            self._spinning,
        )

    def _comm_current_a(self, pack_v: float | None) -> float:
        c = self.config
        return comm_current_a(self.vehicle, self.route.comm_power_w(c), c.current_mode, pack_v)

    def _count_consumed(self, pack: int, s: BatterySample) -> None:
        """The measured charge drawn: the rises of each pack's own counter, summed (a
        charging pack's falling counter is charge received, not drawn). A rise more than
        the pack's current can explain since its last report is a counter that jumped (a
        reset, another pack's count): it starts the pack's count again, uncounted."""
        q = s.consumed_as
        if not math.isfinite(q):
            return
        if self._measured_consumed0 is None:
            # the vehicle counts since its boot, the model since the first sample: align them
            self._measured_consumed0 = self.consumed_model_as
        last = self._pack_counter.get(pack)
        amps_now = abs(s.current_a) if math.isfinite(s.current_a) else MAX_PLAUSIBLE_A
        self._pack_counter[pack] = (q, s.time_ns, amps_now)
        if last is None or q <= last[0]:
            return
        dt = max((s.time_ns - last[1]) / NS, 0.0)
        amps = max(amps_now, last[2])  # the current at either end of the interval
        if q - last[0] <= 2.0 * max(amps, 1.0) * dt + COUNTER_SLACK_AS:
            self._consumed_rise_as += q - last[0]
        else:
            self.counters.note(f"battery {pack}: counter jumped")

    def _apply_pack(self, pack: int) -> None:
        """The packs as the reports tell them: every pack takes the learnt drawable charge
        (omega kept), the reported pack its charge now; the bound wells scale along."""
        fit = self.adaptation.pack
        est = fit.available_as(pack)
        old = self.bank
        base = old.packs[0].battery
        battery = replace(base, capacity_as=float(fit.drawable_as / base.splitting_factor))
        packs = []
        for i, p in enumerate(old.packs):
            scale = battery.capacity_as / p.battery.capacity_as
            y1 = p.state.available_charge_as * scale
            y2 = p.state.bound_charge_as * scale
            if i == pack and est is not None:
                y1 = min(est[0], battery.splitting_factor * battery.capacity_as)
                if fit.placed_now:
                    # placed by a first report: the bound well at rest with it (a pack on
                    # the shelf is in equilibrium, h1 = h2)
                    w = battery.splitting_factor
                    y2 = y1 * (1.0 - w) / w
            packs.append(Pack(battery, KibamState(float(y1), float(y2)), p.role))
        self.bank = PackBank(tuple(packs))
        flying = self._cells.discharging_index
        if self.empty and flying is not None and self._cells.y1[flying] > 0.0:
            self.empty = False  # the vehicle says the pack has charge: it was not empty

    def _settle_pack_count(self, now_ns: int) -> None:
        """The packs the vehicle reports, when the profile has more and the user did not
        say (``--packs``): after ``PACKS_SETTLE_S`` of per-pack reports naming only pack 0,
        the vehicle flies on one pack (a profile's second pack would double its time)."""
        first = self._first_pack_report_ns
        if first is None or self._pack_count_settled or now_ns - first < PACKS_SETTLE_S * NS:
            return
        self._pack_count_settled = True
        cells = self._cells
        if self.config.pack_count is not None or len(cells.y1) <= 1 or self._pack_ids != {0}:
            return
        if cells.discharging_index not in (0, None):
            return
        old = self.bank
        p = old.packs[0]
        self._dropped_packs = old.packs[1:]
        self.bank = PackBank((Pack(p.battery, p.state, PackRole.DISCHARGING),))
        self._pack_note = (
            f"1 pack: the vehicle reports one battery (the profile has {len(old.packs)}; "
            "give --packs to say otherwise)"
        )
        self.adaptation.notes.append(self._pack_note)

    def _restore_packs(self) -> None:
        """A battery the vehicle had not reported speaks after all: the profile's packs are
        back (the dropped ones as they were)."""
        packs = (*self.bank.packs, *self._dropped_packs)
        self._dropped_packs = ()
        self.bank = PackBank(packs)
        if self._pack_note in self.adaptation.notes:
            self.adaptation.notes.remove(self._pack_note)

    def _rebuild_if_learnt(self, now_ns: int) -> None:
        """At most once a mission period: a new vehicle when what was learnt moved."""
        due = self._next_rebuild_ns
        if due is not None and now_ns < due and not self.adaptation.rebuild_now:
            return
        self._next_rebuild_ns = now_ns + int(self.config.mission_period_s * NS)
        vehicle = self.adaptation.vehicle_if_moved()
        if vehicle is None:
            return
        self.vehicle = vehicle
        self.coeffs = coefficients(vehicle.motor)
        self._hover_cache = self._force_cache = None

    def model_fit(self) -> ModelFit:
        return self.adaptation.snapshot(self.now_ns or 0, "rotors" in self.last_seen_ns)

    def _on_position(self, s: PositionSample) -> None:
        pos = s.position_m
        if pos is None:
            if self._has_local and s.source != "LOCAL_POSITION_NED":
                return  # the local frame is preferred (below): lat/lon need no projection
            if math.isfinite(s.lat_deg):
                pos = self.route.to_local(s.lat_deg, s.lon_deg, s.rel_alt_m)
        if pos is None:
            return
        if s.source == "LOCAL_POSITION_NED":
            self._has_local = True
        elif self._has_local:
            return  # the local frame is the vehicle's own; prefer it to re-projected lat/lon
        self._integrate_to(s.time_ns)  # the harvest changes with the distance: close the interval
        self.position = pos
        self.last_seen_ns["position"] = s.time_ns
        self.charge_a, self.harvest_w, self.dlc_distance_m = self._dlc()
        self.route.moved_to(pos, s.velocity_m_s, s.time_ns)

    # --- alerts -----------------------------------------------------------------------------
    def _alert(self, kind: str, severity: str, message: str) -> None:
        if kind in self._alert_kinds:
            return
        self._alert_kinds.add(kind)
        t = self.now_ns or 0
        self.alerts.append(Alert(t, self.elapsed_s(t), kind, severity, message))

    def elapsed_s(self, t_ns: int | None = None) -> float:
        if self.first_ns is None:
            return 0.0
        return ((t_ns if t_ns is not None else (self.now_ns or 0)) - self.first_ns) / NS

    # --- predictions ----------------------------------------------------------------------
    def stale_inputs(self, now_ns: int) -> tuple[str, ...]:
        out = []
        for kind, limit in self.config.stale_after_s.items():
            seen = self.last_seen_ns.get(kind)
            if seen is None:
                if kind == "rotors" and self.load_source == rung.NONE:
                    out.append("rotors: no data")
                continue
            if kind == "rotors" and self.load_source == rung.CURRENT_ONLY:
                continue  # rotors seen once, now ignored (``rotor_source``)
            if (now_ns - seen) / NS > limit:
                out.append(kind)
        return tuple(out)

    def tick(self, now_ns: int | None) -> Estimate | None:
        """Make a prediction if one is due at ``now_ns`` (call it from a live loop too, so
        staleness shows while nothing arrives)."""
        if now_ns is None:
            return None
        if self._next_prediction_ns is not None and now_ns < self._next_prediction_ns:
            return None
        period = int(self.config.prediction_period_s * NS)
        self._next_prediction_ns = (now_ns // period + 1) * period
        self._integrate_to(max(now_ns, self._last_integration_ns or now_ns))
        if self.adaptation.on:
            self._settle_pack_count(now_ns)
            self._rebuild_if_learnt(now_ns)
        if self.load_source == rung.CURRENT_ONLY and self.load.count:
            self.load_spread.update(self.elapsed_s(now_ns), self.load.value, self.consumed_model_as)
        p = self.latest = self._predict(now_ns)
        return self._estimate(p)

    def tick_if_quiet(self, now_ns: int) -> Estimate | None:
        """A prediction at ``now_ns`` of a link that has gone quiet for longer than the
        shortest stale threshold (so staleness shows); None otherwise."""
        last_seen = max(self.last_seen_ns.values(), default=None)
        if last_seen is None:
            return None
        if (now_ns - last_seen) / NS <= min(self.config.stale_after_s.values()):
            return None
        return self.tick(now_ns)

    def _estimate(self, p: Prediction) -> Estimate:
        alerts = self.alerts
        new = tuple(alerts[self._alerts_emitted :]) if len(alerts) > self._alerts_emitted else ()
        self._alerts_emitted = len(alerts)
        mission = self.route.mission
        hb = self.heartbeat
        context = MonitorContext(
            MappingProxyType(dict(self.last_seen_ns)),
            self._stale_after,
            self.system_id,
            None if hb is None else hb.autopilot,
            self.counters.samples,
            None if mission is None else mission.name,
            () if mission is None else mission.waypoints,
            self.route.target_index,
            self.route.hovering(),
            int(self.elapsed_s() * 1000),
        )
        return Estimate(p, self.motor_state(), self.pack_wells(), new, context, self._model_news())

    def _model_news(self) -> ModelFit | None:
        """A snapshot of the learnt vehicle when it changed, at most once a second."""
        ad = self.adaptation
        now = self.now_ns or 0
        version = (ad.current.version, ad.pack.version)
        if version == self._model_sent or now < self._next_model_ns:
            return None
        self._model_sent = version
        self._next_model_ns = now + MODEL_PERIOD_NS
        return ad.snapshot(now, "rotors" in self.last_seen_ns)

    def _predict(self, now_ns: int) -> Prediction:
        c = self.config
        elapsed = self.elapsed_s(now_ns)
        stale = self.stale_inputs(now_ns)
        have_rotors = self.load_source != rung.NONE
        load_seen = (
            self._last_current_ns
            if self.load_source == rung.CURRENT_ONLY
            else self.last_seen_ns.get("rotors")
        )
        evidence = (
            elapsed
            if load_seen is None or self.first_ns is None
            else (load_seen - self.first_ns) / NS
        )
        load = self.load.value if self.load.count else self.discharge_a
        remaining = remaining_res = None
        band = None
        if have_rotors:
            if self.empty:
                remaining = remaining_res = 0.0
            else:
                cells = self._cells
                # the harvest to come: its average over the flight's last minutes (a route
                # comes and goes from the source), not this instant's distance
                harvest = self.harvest.value if self.harvest.count else self.charge_a
                remaining = cells.flight_time_s(max(load, 0.0), harvest)
                remaining_res = cells.flight_time_s(max(load, 0.0), harvest, self.reserve_as)
            band = self.forecaster.band(self, remaining, evidence)
        data_status = "ok"
        if not have_rotors:
            data_status = "no rotor data"
        elif evidence < c.min_evidence_s:
            data_status = "insufficient data"
        if stale:
            data_status = "stale: " + ", ".join(stale)
        if remaining is not None and not math.isfinite(remaining):
            remaining = None  # charging faster than flying: no end in sight
        if remaining_res is not None and not math.isfinite(remaining_res):
            remaining_res = None

        forecaster = self.forecaster
        priced = forecaster.priced_mission(self, now_ns)
        ret_time, ret_charge, ret_margin = forecaster.return_check(self, remaining, priced)
        energy = energy_status(
            have_model_current=have_rotors,
            enough_evidence=evidence >= c.min_evidence_s,
            empty=self.empty,
            return_now=forecaster.return_now,
            remaining_to_reserve_s=remaining_res,
            return_margin_s=ret_margin,
            mission_feasible=priced.feasible,
            safety_margin_s=c.safety_margin_s,
        )

        cells = self._cells
        d = cells.discharging_index
        available, bound, cap = sum(cells.y1), sum(cells.y2), cells.capacity_as
        measured_i = None
        consumed_measured = consumed_err = None
        if self.measured is not None and math.isfinite(self.measured.current_a):
            measured_i = self.measured.current_a
        if self._measured_consumed0 is not None:
            consumed_measured = self._measured_consumed0 + self._consumed_rise_as
            consumed_err = self.consumed_model_as - consumed_measured
        dlc_fields = forecaster.dlc_needs(self, priced)
        mission_age_s = (now_ns - priced.time_ns) / NS if priced.cost is not None else 0.0
        cost = priced.cost
        mission_time = None if cost is None else max(cost.time_s - mission_age_s, 0.0)
        return Prediction(
            time_ns=now_ns,
            elapsed_s=elapsed,
            data_status=data_status,
            energy_status=energy,
            remaining_flight_time_s=remaining,
            remaining_flight_time_to_reserve_s=remaining_res,
            remaining_flight_time_band_s=band,
            predicted_flight_end_s=None if remaining is None else elapsed + remaining,
            mission_remaining_time_s=mission_time,
            mission_remaining_energy_j=None if cost is None else cost.energy_j,
            mission_remaining_charge_as=None if cost is None else cost.charge_as,
            mission_feasible=priced.feasible,
            mission_margin_s=priced.margin_s,
            mission_margin_band_s=priced.margin_band_s,
            return_time_s=ret_time,
            return_charge_as=ret_charge,
            return_margin_s=ret_margin,
            return_now=forecaster.return_now,
            available_charge_as=available,
            bound_charge_as=bound,
            state_of_charge=(available + bound) / cap,
            active_pack=-1 if d is None else d,
            battery_current_a=self.discharge_a,
            load_current_a=load,
            measured_current_a=measured_i,
            current_error_a=self.current_error.mean if self.current_error.count else None,
            consumed_model_as=self.consumed_model_as,
            consumed_measured_as=consumed_measured,
            consumed_error_as=consumed_err,
            dlc_distance_m=self.dlc_distance_m,
            dlc_harvested_power_w=self.harvest_w,
            stale=stale,
            load_source=self.load_source,
            **dlc_fields,
        )

    # --- views for sinks -------------------------------------------------------------------
    def motor_state(self) -> MotorState:
        # the lists hold floats already: tuples of them, NaN speeds (never seen) as 0
        return MotorState(
            self.now_ns or 0,
            tuple([x if -math.inf < x < math.inf else 0.0 for x in self.speeds]),
            tuple(self.accels),
            tuple(self.currents),
            tuple(self.voltages),
            tuple([c * e for c, e in zip(self.currents, self.voltages, strict=True)]),
            self.hover_speed_rad_s(),
            tuple(self.measured_esc_currents),
        )

    def pack_wells(self) -> PackWells:
        b = self.vehicle.battery
        cells = self._cells
        return PackWells(
            self.now_ns or 0,
            tuple(cells.y1),
            tuple(cells.y2),
            tuple(r.value for r in cells.roles),
            cells.capacity_as / len(cells.y1),  # as learnt (the profile's until then)
            b.splitting_factor,
        )

    def with_bank(self, bank: PackBank) -> EnergyMonitor:
        """For tests: start from a given pack state."""
        self.bank = replace(bank)
        return self
