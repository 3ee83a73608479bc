"""The battery reports' bookkeeping: what the vehicle says of its packs, against the model.

A report of the flying pack is the measured current (the current filter's window, or the
load itself when no rotor speeds are fresh: :mod:`.load_inputs`), its coulomb counter (the
measured charge drawn, and what a gap in the rotor data really drew), its remaining charge
(the packs placed as the reports tell them) and the vehicle's own low-battery level; a
report of another pack is the harvest when no DLC source is known. The packs the vehicle
reports settle the pack count when the profile has more. A mixin of
:class:`~uav_energy.estimator.monitor.EnergyMonitor`: the monitor's state is its own.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import TYPE_CHECKING

from uav_energy.estimator import load_source as rung
from uav_energy.estimator.pack_voltage import place_from_voltage
from uav_energy.model.kibam import KibamState
from uav_energy.model.load import comm_current_a
from uav_energy.model.pack import Pack, PackBank, PackRole
from uav_energy.samples import BatterySample

if TYPE_CHECKING:
    from uav_energy.estimator.adaptation import Adaptation
    from uav_energy.estimator.config import MonitorConfig
    from uav_energy.estimator.prediction import Counters, Prediction
    from uav_energy.estimator.route import RouteTracker
    from uav_energy.estimator.stats import ErrorStats
    from uav_energy.model.pack import PackCells
    from uav_energy.model.params import VehicleParams
    from uav_energy.samples import HeartbeatSample

NS = 1_000_000_000
PACKS_SETTLE_S = 10.0
MAX_PLAUSIBLE_A = 500.0
COUNTER_SLACK_AS = 36.0
"""A counter's rise within this of what the current explains is a rise (10 mAh: resolution
and timing)."""
VEHICLE_LOW_STATES = {2: "low", 3: "critical", 4: "emergency"}
"""MAV_BATTERY_CHARGE_STATE levels that are the vehicle's own low-battery failsafe."""
FRESH_ROTORS_NS = NS // 2
"""A battery current is compared with rotor speeds at most this old."""


class PackReports:
    """The battery reports' bookkeeping (a mixin of the monitor)."""

    if TYPE_CHECKING:
        config: MonitorConfig
        vehicle: VehicleParams
        adaptation: Adaptation
        counters: Counters
        route: RouteTracker
        current_error: ErrorStats
        bank: PackBank
        _cells: PackCells
        measured: BatterySample | None
        heartbeat: HeartbeatSample | None
        latest: Prediction | None
        last_seen_ns: dict[str, int]
        load_source: str
        discharge_a: float
        charge_a: float
        consumed_model_as: float
        empty: bool
        vehicle_low_s: float | None
        accels: list[float]
        _prev_speeds: list[float]
        _spinning: list[bool]
        _last_rotor_ns: int | None
        _measured_consumed0: float | None
        _measured_charge_a: float
        _pack_counter: dict[int, tuple[float, int, float]]
        _consumed_rise_as: float
        _battery_status_seen: bool
        _first_pack_report_ns: int | None
        _pack_count_settled: bool
        _pack_ids: set[int]
        _dropped_packs: tuple[Pack, ...]
        _pack_note: str
        _gap_drawn_as: float
        _flying_counter: tuple[float, float, int] | None

        def _integrate_to(self, t_ns: int) -> None: ...
        def _alert(self, kind: str, severity: str, message: str) -> None: ...
        def _take_rung(self, source: str, t_ns: int) -> bool: ...
        def _drive_by_current(self, s: BatterySample) -> None: ...
        def elapsed_s(self, t_ns: int | None = None) -> float: ...
        def dlc_source(self) -> tuple[float, float, float] | None: ...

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
            placed = self.adaptation.observe_pack(pack, s.remaining_fraction, counter)
            if placed or self._place_by_voltage(pack, s, counter):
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

    def _place_by_voltage(self, pack: int, s: BatterySample, counter: float) -> bool:
        """The flying pack's first report with no usable remaining % but a voltage: placed
        where the profile's open-circuit voltage curve puts it (:mod:`.pack_voltage`), or
        kept full and the note says why. Once per pack. True when placed."""
        fit = self.adaptation.pack
        fill = s.remaining_fraction
        if self.adaptation.frozen or fit.seen(pack) or fit.voltage_tried[pack]:
            return False
        if math.isfinite(fill) and 0.0 <= fill <= 1.0:
            return False  # a remaining % places it (its counter is what was missing)
        if pack != (self._cells.discharging_index or 0) or not s.voltage_v > 0:
            return False
        fit.voltage_tried[pack] = True
        hb = self.heartbeat
        disarmed = hb is not None and hb.system_status not in rung.ARMED_STATES
        placed = place_from_voltage(
            self.bank.packs[pack].battery, pack, s.voltage_v, s.current_a, disarmed
        )
        self.adaptation.notes.append(placed.why)
        if placed.fill is None:
            return False
        q = counter if math.isfinite(counter) else self.consumed_model_as
        return fit.place(pack, placed.fill, placed.sigma, q)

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
