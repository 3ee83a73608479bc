"""The online energy monitor: one sample at a time, constant work per sample.

Per rotor sample: the speeds (mechanical rad/s) and a low-pass dv/dt give each motor's
current, voltage and power (``model.motor``), the battery current in the chosen mode
(``model.load``), the DLC harvest from the distance to the source (``model.dlc``); the packs
(``model.pack``/``kibam``) are advanced in closed form over the interval since the previous
sample at the previous load (zero-order hold), handing over when a pack empties.

Predictions are made every ``prediction_period_s`` of source time (:mod:`.forecast` prices
the remaining mission, the return and the DLC needs); the remaining mission is re-priced
every ``mission_period_s`` (and when the target changes) and aged in between.

The colder inputs live in mixins of their own: the load ladder's rungs below the ESC rpm
(:mod:`.load_inputs`) and the battery reports' bookkeeping (:mod:`.pack_reports`).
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
from uav_energy.estimator.estimate import Estimate, MonitorContext, pricing_state
from uav_energy.estimator.forecast import Forecaster
from uav_energy.estimator.load_inputs import DERIVED_RUNGS, THRUST_TAU_S, LoadInputs
from uav_energy.estimator.load_spread import LoadSpread
from uav_energy.estimator.pack_reports import PackReports
from uav_energy.estimator.phase_currents import PhaseCurrents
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
from uav_energy.model.load import (
    battery_current_from_rotors_a,
    charge_current_a,
)
from uav_energy.model.motor import coefficients, operating_points
from uav_energy.model.pack import (
    Pack,
    PackBank,
    PackCells,
    advance_flight,
)
from uav_energy.model.voltage import open_circuit_voltage_v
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
MODEL_PERIOD_NS = NS


class EnergyMonitor(LoadInputs, PackReports):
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
        self.phase_currents = PhaseCurrents()
        """The measured current per flight phase (prices the mission on current only)."""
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
        if pack_v is None and self.config.current_mode == "power_balance":
            pack_v = self.model_pack_voltage_v()  # unmeasured: the model pack's, as the sim's
        i_bat = float(
            battery_current_from_rotors_a(
                self.vehicle, self.currents, powers, comm, self.config.current_mode, pack_v
            )
        )
        self.discharge_a = 0.0 if self.empty else i_bat

    def model_pack_voltage_v(self) -> float | None:
        """The flying pack's open-circuit voltage from the monitor's KiBaM (None: none
        flies): the power balance's divisor when the vehicle reports no voltage."""
        d = self._cells.discharging_index
        if d is None:
            return None
        return open_circuit_voltage_v(self.vehicle.battery, self._cells.y1[d])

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
        self.phase_currents.observe_velocity(s.time_ns, s.velocity_m_s)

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
        return Estimate(
            p,
            self.motor_state(),
            self.pack_wells(),
            new,
            context,
            self._model_news(),
            pricing_state(self, self.forecaster.priced, p.time_ns),
        )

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
