"""The synthetic vehicle's truth: a mission flown with the paper's model, step by step.

Every number here comes from :mod:`uav_energy.model`: legs from ``motion.plan_leg`` and
``trajectory.LegTimeline`` (the six-stage control law), rotor currents and voltages from
``motor``, the battery current from ``load``, DLC harvest from ``dlc``, the packs from
``pack``/``kibam`` (closed form), the pack voltage from ``voltage``. There is no second copy
of the physics.

Time advances in :meth:`FlightEngine.advance` by any dt; each call is split at the control
law's switching times and at ``physics_dt_s``, so with no motor lag the rotor commands are
constant over every sub-step and the KiBaM closed form integrates them exactly. With a
first-order motor lag tau, the rotor speed relaxes exponentially to its command and the
current is evaluated at the sub-step midpoint (speed and dv/dt = (command - v)/tau).

An unpowered rotor (command 0) draws no current, whatever it still spins at (it coasts).
When the discharging pack's available well empties, the fullest other pack takes over; when
none can, the vehicle is empty (``empty_time_s``: the flight time) and it ends as a real one
does: it can no longer hold its thrust. Its rotors coast down and it comes down where it was
(:mod:`uav_energy.model.descent`: the descent is computed once, at the empty instant), lands
and disarms (``disarm_time_s``). The mission is not followed any further (no waypoint is
reached, no new mission is taken), and the packs only rest or take the DLC harvest.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from uav_energy.errors import InfeasibleError
from uav_energy.missions.mission import Mission, Waypoint
from uav_energy.model import dlc, hover, kibam, motion, voltage
from uav_energy.model.descent import DescentState, UnpoweredDescent
from uav_energy.model.load import CurrentMode, battery_current_from_rotors_a, charge_current_a
from uav_energy.model.motor import (
    Variant,
    coefficients,
    rotor_current_a,
    rotor_voltage_v,
)
from uav_energy.model.pack import PackBank, PackRole, advance_flight
from uav_energy.model.params import VehicleParams
from uav_energy.model.power_balance import (
    advance_flight_at_power,
    flying_intake_a,
    stretch_current_a,
)
from uav_energy.model.trajectory import LegTimeline
from uav_energy.sim.gusts import GustModel

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class SimOptions:
    physics_dt_s: float = 0.02
    motor_lag_s: float = 0.0
    current_mode: CurrentMode = "paper"
    pack_count: int | None = None
    """None: the vehicle profile's pack_count."""
    gust_amplitude_n: float = 0.0
    gust_period_s: float = 8.0
    seed: int = 0
    variant: Variant = "corrected"
    initial_state_of_charge: tuple[float, ...] = ()
    """Per pack, in [0, 1]; missing packs start full. Wells start at equilibrium."""

    def __post_init__(self) -> None:
        if not (self.physics_dt_s > 0 and math.isfinite(self.physics_dt_s)):
            raise InfeasibleError(f"physics step must be > 0 s, got {self.physics_dt_s!r}")
        if self.motor_lag_s < 0:
            raise InfeasibleError(f"motor lag must be >= 0 s, got {self.motor_lag_s!r}")
        if self.pack_count is not None and self.pack_count < 1:
            raise InfeasibleError(f"pack count must be >= 1, got {self.pack_count!r}")


@dataclass(frozen=True)
class PackTruth:
    available_charge_as: float
    bound_charge_as: float
    role: str
    voltage_v: float
    """At its terminals under its current: OCV - I R_int (:mod:`uav_energy.model.voltage`)."""
    current_a: float
    """Signed: positive = charging."""
    consumed_charge_as: float
    """The pack's own coulomb counter, as its BMS keeps it: the net charge drawn from it
    since the start (discharge minus the charge it received), from its KiBaM wells."""
    consumed_energy_j: float
    """The net energy drawn from it since the start, at its terminal voltage."""


@dataclass(frozen=True)
class TruthSample:
    """The vehicle's true state at ``time_s`` (seconds since the simulation started)."""

    time_s: float
    phase: str
    """"leg", "hover", "loiter" (mission done) or "empty" (no pack can power the flight:
    descending, then on the ground)."""
    stage: int
    target_index: int
    """Index into the mission's waypoints of the waypoint flown to or held."""
    position_m: Vec3
    velocity_m_s: Vec3
    pitch_rad: float
    roll_rad: float
    rotor_commands_rad_s: tuple[float, ...]
    rotor_speeds_rad_s: tuple[float, ...]
    rotor_accels_rad_s2: tuple[float, ...]
    rotor_currents_a: tuple[float, ...]
    rotor_voltages_v: tuple[float, ...]
    comm_power_w: float
    discharge_current_a: float
    charge_current_a: float
    harvested_power_w: float
    dlc_distance_m: float
    dlc_source_power_w: float
    wind_force_n: Vec3
    external_force_n: Vec3
    packs: tuple[PackTruth, ...]
    active_pack: int
    consumed_charge_as: float
    consumed_energy_j: float
    empty_time_s: float | None
    armed: bool = True
    """False once the vehicle, on an empty pack, is on the ground with its rotors stopped."""


@dataclass(frozen=True)
class _Evaluation:
    """The truth of the last physics step (what :meth:`FlightEngine.sample` reports)."""

    a_mid: np.ndarray
    cmd: np.ndarray
    i_r: np.ndarray
    e_r: np.ndarray
    comm: float
    i_dis: float
    i_ch: float
    p0: float
    d: float
    ps: float


@dataclass
class _Segment:
    kind: str  # "leg" | "hover" | "loiter"
    index: int
    duration_s: float
    timeline: LegTimeline | None = None
    comm_power_w: float = 0.0
    elapsed_s: float = 0.0

    def next_switch_after(self, t: float) -> float:
        if self.timeline is not None:
            return min(self.timeline.next_switch_after(t), self.duration_s)
        return self.duration_s


@dataclass(frozen=True)
class MissionComplete:
    """The last item of a mission done: its last leg flown and its hold spent."""

    time_s: float
    """Sim seconds since the start."""
    charge_as: float
    """The charge drawn from all packs until then (the discharge current integrated,
    before any DLC harvest: what the planner's ``total_charge_as`` prices)."""


@dataclass
class Event:
    time_s: float
    kind: str  # "reached" | "current" | "swap" | "empty" | "disarmed" | "mission_replaced"
    index: int = -1


@dataclass
class _Accum:
    consumed_charge_as: float = 0.0
    consumed_energy_j: float = 0.0
    events: list[Event] = field(default_factory=list)
    pack_energy_j: list[float] = field(default_factory=list)


class FlightEngine:
    """Flies ``mission`` with ``vehicle``; :meth:`advance` moves time, :meth:`sample` reads it."""

    def __init__(
        self, vehicle: VehicleParams, mission: Mission, options: SimOptions | None = None
    ) -> None:
        self.vehicle = vehicle
        self.options = options or SimOptions()
        self.coeffs = coefficients(vehicle.motor, self.options.variant)
        self.gusts = GustModel(
            self.options.gust_amplitude_n, self.options.gust_period_s, self.options.seed
        )
        count = self.options.pack_count or vehicle.pack_count
        self.bank = PackBank.full(vehicle.battery, count, charging=count > 1)
        if self.options.initial_state_of_charge:
            from dataclasses import replace as _replace

            packs = list(self.bank.packs)
            for i, soc in enumerate(self.options.initial_state_of_charge[:count]):
                packs[i] = _replace(packs[i], state=kibam.KibamState.full(vehicle.battery, soc))
            self.bank = PackBank(tuple(packs))
        self._pack_charge0_as = tuple(p.state.total_charge_as for p in self.bank.packs)
        self.mission = mission
        self.t = 0.0
        self.position = np.asarray(mission.start_m, dtype=float)
        self._acc = _Accum(pack_energy_j=[0.0] * count)
        self._pending: Mission | None = None
        self.empty_time_s: float | None = None
        self.descent: UnpoweredDescent | None = None
        """From the empty instant on: the rotors coasting down and the vehicle coming down."""
        self.disarm_time_s: float | None = None
        """When the vehicle, on the ground with its rotors stopped, disarms (known at empty)."""
        self._descent_state: DescentState | None = None
        self._descent_xy = (0.0, 0.0)
        self._disarmed = False
        self.mission_complete: MissionComplete | None = None
        """When the last item of the mission flown completed (None: not yet, or never)."""
        self._check_feasible(mission)
        self._queue: deque[_Segment] = deque(self._segments_for(mission))
        self._current: _Segment | None = None
        f_e = self.external_force_n(0.0)
        v_h = float(hover.hover_rotor_speed_rad_s(vehicle.airframe, f_e))
        self.rotor_speeds = np.full(4, v_h)
        self._last: _Evaluation | None = None
        self._start_next()
        self._evaluate(0.0, 0.0)

    # --- forces -------------------------------------------------------------------------
    def wind_force_n(self, t: float) -> np.ndarray:
        base = np.asarray(self.mission.wind_force_n, dtype=float)
        return base + self.gusts.force_n(t)

    def external_force_n(self, t: float) -> np.ndarray:
        if self.mission.external_force_n is not None:
            return np.asarray(self.mission.external_force_n, dtype=float) + self.gusts.force_n(t)
        return hover.external_force_n(self.vehicle.airframe, self.wind_force_n(t))

    # --- mission ------------------------------------------------------------------------
    def _check_feasible(self, mission: Mission) -> None:
        """Plan every leg once with the nominal force, so a mission the UAV cannot fly is
        refused before anything is sent."""
        start = np.asarray(mission.start_m, dtype=float)
        ends = np.array([w.position_m for w in mission.waypoints], dtype=float)
        starts = np.vstack([start[None, :], ends[:-1]])
        f_e = self.external_force_n(0.0)
        hover.check_can_hold(
            self.vehicle.airframe, float(np.linalg.norm(f_e)) + self.gusts.amplitude_n
        )
        motion.plan_leg(
            self.vehicle.airframe,
            self.coeffs,
            starts,
            ends,
            f_e,
            rotor_speed_rad_s=self._rotor_speed(mission),
            variant=self.options.variant,
        )

    def _rotor_speed(self, mission: Mission) -> float:
        return mission.rotor_speed_rad_s or self.vehicle.airframe.max_rotor_speed_rad_s

    def _segments_for(self, mission: Mission) -> list[_Segment]:
        segs: list[_Segment] = []
        for i, wp in enumerate(mission.waypoints):
            segs.append(_Segment("leg", i, math.nan, comm_power_w=mission.travel_comm_power_w))
            if wp.hold_s > 0:
                segs.append(
                    _Segment("hover", i, wp.hold_s, comm_power_w=self._hover_power(mission, wp))
                )
        last = len(mission.waypoints) - 1
        segs.append(_Segment("loiter", last, math.inf, comm_power_w=mission.comm_power_w))
        return segs

    @staticmethod
    def _hover_power(mission: Mission, wp: Waypoint) -> float:
        return mission.comm_power_w if wp.comm_power_w is None else wp.comm_power_w

    def replace_mission(self, mission: Mission) -> None:
        """Fly ``mission`` from where the vehicle is once the current leg ends (at once if
        hovering or loitering); raises InfeasibleError (keeping the old one) if it cannot."""
        if self.empty_time_s is not None:
            raise InfeasibleError("the pack is empty: the vehicle cannot fly a mission")
        probe = Mission(**{**mission.__dict__, "start_m": tuple(self.position.tolist())})
        self._check_feasible(probe)
        self._pending = mission
        if self._current is not None and self._current.kind != "leg":
            self._current.duration_s = self._current.elapsed_s

    def _start_next(self) -> None:
        if self._pending is not None:
            mission, self._pending = self._pending, None
            self.mission = mission
            self._queue = deque(self._segments_for(mission))
            self._acc.events.append(Event(self.t, "mission_replaced"))
            self.mission_complete = None
        seg = self._queue.popleft()
        if seg.kind == "loiter" and self.mission_complete is None:
            self.mission_complete = MissionComplete(self.t, self._acc.consumed_charge_as)
        if seg.kind == "leg":
            target = np.asarray(self.mission.waypoints[seg.index].position_m, dtype=float)
            f_e = self.external_force_n(self.t)
            plan = motion.plan_leg(
                self.vehicle.airframe,
                self.coeffs,
                self.position,
                target,
                f_e,
                rotor_speed_rad_s=self._rotor_speed(self.mission),
                variant=self.options.variant,
            )
            v_h = float(hover.hover_rotor_speed_rad_s(self.vehicle.airframe, f_e))
            seg.timeline = LegTimeline(plan, v_h)
            seg.duration_s = seg.timeline.duration_s
            self._acc.events.append(Event(self.t, "current", seg.index))
        self._current = seg

    def _finish_segment(self) -> None:
        seg = self._current
        assert seg is not None
        if seg.kind == "leg":
            self.position = np.asarray(self.mission.waypoints[seg.index].position_m, dtype=float)
            self._acc.events.append(Event(self.t, "reached", seg.index))
        self._start_next()

    @property
    def current_segment(self) -> _Segment:
        """What the vehicle is doing (or was doing when its packs ran dry)."""
        assert self._current is not None  # set in __init__
        return self._current

    def pop_events(self) -> list[Event]:
        ev, self._acc.events = self._acc.events, []
        return ev

    # --- time ---------------------------------------------------------------------------
    def _commands(
        self, seg: _Segment, t_mid: float
    ) -> tuple[np.ndarray, int, np.ndarray, float, float]:
        """Rotor commands, stage, position, pitch, roll at segment time t_mid."""
        if self.empty_time_s is not None:
            return np.zeros(4), 0, self.position, 0.0, 0.0
        if seg.timeline is not None:
            st = seg.timeline.state(t_mid)
            return (
                np.asarray(st.rotor_speeds_rad_s),
                st.stage,
                np.asarray(st.position_m),
                st.pitch_rad,
                st.roll_rad,
            )
        f_e = self.external_force_n(self.t)
        v_h = float(hover.hover_rotor_speed_rad_s(self.vehicle.airframe, f_e))
        from uav_energy.model.attitude import attitude_from_thrust

        att = attitude_from_thrust(-f_e)
        return np.full(4, v_h), 6, self.position, float(att.pitch_rad), float(att.roll_rad)

    def advance(self, dt: float) -> None:
        """Move the truth forward by ``dt`` seconds."""
        if not (dt >= 0 and math.isfinite(dt)):
            raise InfeasibleError(f"time step must be finite and >= 0, got {dt!r}")
        end = self.t + dt
        while self.t < end - 1e-12:
            if self.descent is not None:
                self._integrate_unpowered(self._unpowered_step(end))
                continue
            seg = self._current
            assert seg is not None
            until_switch = seg.next_switch_after(seg.elapsed_s) - seg.elapsed_s
            h = min(end - self.t, self._max_step(seg), max(until_switch, 0.0))
            if until_switch <= 1e-12:
                self._finish_segment()
                continue
            self._integrate(seg, h)
            if self.descent is None and seg.elapsed_s >= seg.duration_s - 1e-12:
                self._finish_segment()

    def _max_step(self, seg: _Segment) -> float:
        """The physics step bounds a sub-step only where something changes within a control
        interval: motor lag, gusts, the DLC distance along a leg, or (power balance) the
        pack voltage the current divides by, which falls as the pack drains. Elsewhere the
        command and the load are constant and the closed form is exact over any length."""
        o = self.options
        varying = o.motor_lag_s > 0 or o.gust_amplitude_n > 0 or o.current_mode != "paper"
        if seg.kind == "leg" and self.mission.dlc_source_m is not None:
            varying = True
        return o.physics_dt_s if varying else math.inf

    def _integrate(self, seg: _Segment, h: float) -> None:
        cmd, _, _, _, _ = self._commands(seg, seg.elapsed_s + 0.5 * h)
        current = self._evaluate(seg.elapsed_s + 0.5 * h, h, cmd)
        before = self.bank
        drawn: float | None = None
        if self.options.current_mode == "power_balance":
            # the current follows the flying pack's voltage, solved over the step (and cut
            # where a pack empties): the rule the pricer uses for its stages and holds
            self.bank, events, drawn = advance_flight_at_power(
                self.bank,
                current["power"],
                self.vehicle.avionics.current_a,
                current["charge"],
                h,
            )
        else:
            self.bank, events = advance_flight(
                self.bank, current["discharge"], current["charge"], h
            )
        self._count_packs(before, h)
        powered_s = h
        for ev in events:
            if ev.kind == "empty":
                powered_s = ev.offset_s
                self.empty_time_s = self.t + ev.offset_s
                self._acc.events.append(Event(self.empty_time_s, "empty"))
            else:
                self._acc.events.append(Event(self.t + ev.offset_s, "swap", ev.pack_index))
        self._account(current, powered_s, drawn)
        if self.empty_time_s is not None:
            self._start_descent(seg, cmd, powered_s)
            seg.elapsed_s += powered_s
            self.t += h
            self._follow_descent()
            return
        self._advance_rotors(cmd, h)
        seg.elapsed_s += h
        self.t += h
        if seg.timeline is not None:
            t_leg = min(seg.elapsed_s, seg.duration_s)
            self.position = np.asarray(seg.timeline.state(t_leg).position_m)

    # --- the end of the flight ----------------------------------------------------------
    def _start_descent(self, seg: _Segment, cmd: np.ndarray, powered_s: float) -> None:
        """The pack emptied ``powered_s`` into the step: from the vehicle's height, vertical
        speed and rotor speeds at that instant, the rest of its flight is a descent."""
        t_seg = seg.elapsed_s + powered_s
        position, climb = self.position, 0.0
        if seg.timeline is not None:
            st = seg.timeline.state(min(t_seg, seg.duration_s))
            position, climb = np.asarray(st.position_m), float(st.velocity_m_s[2])
        tau = self.options.motor_lag_s
        speeds = cmd if tau == 0.0 else cmd + (self.rotor_speeds - cmd) * math.exp(-powered_s / tau)
        self.descent = UnpoweredDescent(
            self.vehicle.airframe, self.vehicle.motor, float(position[2]), climb, speeds.tolist()
        )
        self._descent_xy = (float(position[0]), float(position[1]))
        assert self.empty_time_s is not None
        self.disarm_time_s = self.empty_time_s + self.descent.disarm_time_s

    def _unpowered_step(self, end: float) -> float:
        """Up to ``end``, split where the vehicle disarms and, while it comes down under a
        DLC source, at the physics step (the harvest changes with the height)."""
        assert self.disarm_time_s is not None
        h = end - self.t
        if self.t < self.disarm_time_s - 1e-12:
            h = min(h, self.disarm_time_s - self.t)
            if self.mission.dlc_source_m is not None:
                h = min(h, self.options.physics_dt_s)
        return h

    def _integrate_unpowered(self, h: float) -> None:
        """Nothing is drawn: the packs rest, or take the DLC harvest at the position."""
        _, _, p0 = self._dlc()
        before = self.bank
        self.bank = self.bank.step(0.0, float(charge_current_a(self.vehicle, p0)), h)
        self._count_packs(before, h)
        self.t += h
        self._follow_descent()

    def _follow_descent(self) -> None:
        """Position and rotors from the descent at the engine's time; the disarm event."""
        assert self.descent is not None and self.empty_time_s is not None
        assert self.disarm_time_s is not None
        st = self._descent_state = self.descent.state(self.t - self.empty_time_s)
        x, y = self._descent_xy
        self.position = np.array([x, y, st.height_m])
        self.rotor_speeds = np.asarray(st.rotor_speeds_rad_s, dtype=float)
        self._evaluate_unpowered(st)
        if not self._disarmed and self.t >= self.disarm_time_s - 1e-12:
            self._disarmed = True
            self._acc.events.append(Event(self.disarm_time_s, "disarmed"))

    def _evaluate_unpowered(self, st: DescentState) -> None:
        d, ps, p0 = self._dlc()
        zeros = np.zeros(4)
        self._last = _Evaluation(
            np.asarray(st.rotor_accels_rad_s2, dtype=float),
            zeros,
            zeros,
            zeros,
            0.0,
            0.0,
            float(charge_current_a(self.vehicle, p0)),
            float(p0),
            float(d),
            float(ps),
        )

    @property
    def armed(self) -> bool:
        """Armed until, on an empty pack, the vehicle is on the ground and its rotors stopped."""
        return not self._disarmed

    def _advance_rotors(self, cmd: np.ndarray, h: float) -> None:
        tau = self.options.motor_lag_s
        if tau == 0.0:
            self.rotor_speeds = cmd.copy()
        else:
            self.rotor_speeds = cmd + (self.rotor_speeds - cmd) * math.exp(-h / tau)

    def _count_packs(self, before: PackBank, h: float) -> None:
        """Each pack's energy counter over a step: the net charge it gave (its wells' total
        before minus after: a KiBaM's total changes by its external current alone) at its
        terminal voltage at the start of the step, under that step's mean current (the
        I R_int sag; none with the default R_int = 0)."""
        for i, (b, a) in enumerate(zip(before.packs, self.bank.packs, strict=True)):
            drawn = b.state.total_charge_as - a.state.total_charge_as
            if drawn != 0.0 and h > 0.0:
                v = voltage.terminal_voltage_v(b.battery, b.state, drawn / h)
                self._acc.pack_energy_j[i] += drawn * v

    def _account(self, current: dict[str, float], dt: float, drawn_as: float | None) -> None:
        """The flight's counters over a step powered for ``dt``: the charge drawn (the
        discharge current integrated; ``drawn_as`` when the power balance solved it), and
        its energy at the terminal voltage at the step's start."""
        if drawn_as is None:
            self._acc.consumed_charge_as += current["discharge"] * dt
            self._acc.consumed_energy_j += current["discharge"] * current["pack_voltage"] * dt
        else:
            self._acc.consumed_charge_as += drawn_as
            self._acc.consumed_energy_j += drawn_as * current["pack_voltage"]

    def _evaluate(
        self, t_seg_mid: float, h: float, cmd: np.ndarray | None = None
    ) -> dict[str, float]:
        """Electrical state over a sub-step: rotor speeds/accels at its midpoint, currents."""
        seg = self._current
        assert seg is not None
        if cmd is None:
            cmd, _, _, _, _ = self._commands(seg, t_seg_mid)
        tau = self.options.motor_lag_s
        if tau == 0.0 or h == 0.0:
            v_mid, a_mid = cmd.copy(), np.zeros(4)
        else:
            v_mid = cmd + (self.rotor_speeds - cmd) * math.exp(-0.5 * h / tau)
            a_mid = (cmd - v_mid) / tau
        powered = cmd > 0.0
        m = self.vehicle.motor
        i_r = np.where(powered, rotor_current_a(m, v_mid, a_mid), 0.0)
        e_r = np.where(powered, rotor_voltage_v(m, v_mid, a_mid), 0.0)
        comm = seg.comm_power_w
        idx = self.bank.index_of(PackRole.DISCHARGING)
        d, ps, p0 = self._dlc()
        i_ch = float(charge_current_a(self.vehicle, p0))
        power_w = float(np.sum(e_r * i_r)) + comm
        if self.options.current_mode == "power_balance" and idx is not None:
            # the power through the flying pack's open-circuit voltage over the step (the
            # sag is not fed back: docs/model.md): :mod:`uav_energy.model.power_balance`
            pack = self.bank.packs[idx]
            offered = flying_intake_a(self.bank, idx, i_ch)
            i_dis = stretch_current_a(
                pack.battery,
                pack.state.available_charge_as,
                pack.state.bound_charge_as,
                power_w,
                self.vehicle.avionics.current_a,
                offered,
                h,
            )
        else:
            i_dis = float(
                battery_current_from_rotors_a(
                    self.vehicle, i_r, e_r * i_r, comm, self.options.current_mode, None
                )
            )
        pack_v = 0.0
        if idx is not None:  # at the pack's terminals: the I R_int sag under this current
            drawn_a = -self.bank.signed_current_a(idx, i_dis, i_ch)
            pack_v = voltage.terminal_voltage_v(
                self.vehicle.battery, self.bank.packs[idx].state, drawn_a
            )
        self._last = _Evaluation(
            np.asarray(a_mid, dtype=float),
            np.asarray(cmd, dtype=float),
            np.asarray(i_r, dtype=float),
            np.asarray(e_r, dtype=float),
            float(comm),
            i_dis,
            i_ch,
            float(p0),
            float(d),
            float(ps),
        )
        return {"discharge": i_dis, "charge": i_ch, "pack_voltage": pack_v, "power": power_w}

    def _dlc(self) -> tuple[float, float, float]:
        src = self.mission.dlc_source_m
        if src is None:
            return math.nan, 0.0, 0.0
        h = dlc.harvest_at(
            self.vehicle.dlc,
            self.position,
            src,
            self.vehicle.battery.max_charge_power_w,
            self.mission.dlc_source_power_w,
        )
        return h.distance_m, h.source_power_w, h.harvested_power_w

    # --- reading ------------------------------------------------------------------------
    def sample(self) -> TruthSample:
        seg = self._current
        assert seg is not None
        _cmd, stage, pos, pitch, roll = self._commands(seg, seg.elapsed_s)
        if seg.timeline is None or self.empty_time_s is not None:
            pos = self.position
        vel: tuple[float, float, float] = (0.0, 0.0, 0.0)
        if self._descent_state is not None:
            vel = (0.0, 0.0, self._descent_state.vertical_speed_m_s)  # level, straight down
        elif seg.timeline is not None:
            vel = seg.timeline.state(seg.elapsed_s).velocity_m_s
        last = self._last
        assert last is not None  # evaluated in __init__
        phase = "empty" if self.empty_time_s is not None else seg.kind
        packs = []
        for i, p in enumerate(self.bank.packs):
            signed = self.bank.signed_current_a(i, last.i_dis, last.i_ch)
            packs.append(
                PackTruth(
                    p.state.available_charge_as,
                    p.state.bound_charge_as,
                    p.role.value,
                    voltage.terminal_voltage_v(p.battery, p.state, -signed),
                    signed,
                    self._pack_charge0_as[i] - p.state.total_charge_as,
                    self._acc.pack_energy_j[i],
                )
            )
        active = self.bank.index_of(PackRole.DISCHARGING)
        f_w = self.wind_force_n(self.t)
        f_e = self.external_force_n(self.t)

        def tup(x: object) -> tuple[float, ...]:
            return tuple(float(v) for v in np.asarray(x))

        def vec3(x: object) -> tuple[float, float, float]:
            a, b, c = (float(v) for v in np.asarray(x))
            return a, b, c

        return TruthSample(
            time_s=self.t,
            phase=phase,
            stage=0 if phase == "empty" else stage,
            target_index=seg.index,
            position_m=vec3(pos),
            velocity_m_s=vec3(vel),
            pitch_rad=pitch,
            roll_rad=roll,
            rotor_commands_rad_s=tup(last.cmd),
            rotor_speeds_rad_s=tup(self.rotor_speeds),
            rotor_accels_rad_s2=tup(last.a_mid),
            rotor_currents_a=tup(last.i_r),
            rotor_voltages_v=tup(last.e_r),
            comm_power_w=last.comm,
            discharge_current_a=last.i_dis,
            charge_current_a=last.i_ch,
            harvested_power_w=last.p0,
            dlc_distance_m=last.d,
            dlc_source_power_w=last.ps,
            wind_force_n=vec3(f_w),
            external_force_n=vec3(f_e),
            packs=tuple(packs),
            active_pack=-1 if active is None else active,
            consumed_charge_as=self._acc.consumed_charge_as,
            consumed_energy_j=self._acc.consumed_energy_j,
            empty_time_s=self.empty_time_s,
            armed=self.armed,
        )


def fly_to_empty(
    vehicle: VehicleParams,
    mission: Mission,
    options: SimOptions | None = None,
    limit_s: float = 24 * 3600.0,
) -> float | None:
    """The truth: when the last pack's available charge reaches 0 flying ``mission`` to the end
    (the flight engine alone, as fast as it computes); None if not within ``limit_s``."""
    engine = FlightEngine(vehicle, mission, options)
    while engine.empty_time_s is None:
        engine.advance(60.0)
        if engine.t > limit_s:
            return None
    return engine.empty_time_s
