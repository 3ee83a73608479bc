"""The synthetic MAVLink vehicle: the flight engine's truth, spoken as an autopilot speaks.

One loop, no threads: advance the truth to the next telemetry slot, send what is due
(through the fault injector), answer what arrived (mission protocol both ways, commands,
parameters, time sync), record what went on the wire, and keep wall time at ``speed`` x
real time (``speed = 0``: as fast as possible). Sim time starts at 0 = boot; Unix time is
``start_unix_s + sim time`` in every timestamp, so a run at any speed is self-consistent.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

from uav_energy.errors import InfeasibleError, UavEnergyError
from uav_energy.mavlink import encode
from uav_energy.mavlink.connection import Link
from uav_energy.mavlink.dialect import mavlink
from uav_energy.mavlink.mission_server import MissionServer
from uav_energy.missions.items import MissionItem
from uav_energy.missions.mission import Mission
from uav_energy.model.params import VehicleParams, to_profile_dict
from uav_energy.sim.faults import FaultConfig, FaultInjector
from uav_energy.sim.flight import FlightEngine, SimOptions, TruthSample
from uav_energy.sim.telemetry import DEFAULT_RATES_HZ, MESSAGE_IDS, Schedule, TelemetryEncoder
from uav_energy.sim.truth_topic import (
    TRUTH_SCHEMA,
    TRUTH_STATE_TOPIC,
    TRUTH_SUMMARY_SCHEMA,
    TRUTH_SUMMARY_TOPIC,
    truth_payload,
)


@dataclass(frozen=True)
class VehicleConfig:
    connect: str = "udpout:127.0.0.1:14550"
    speed: float = 1.0
    duration_s: float | None = None
    tail_s: float = 5.0
    """With no duration: keep talking this long after the vehicle, on an empty pack, has
    come down and disarmed, then stop."""
    record: Path | None = None
    system_id: int = 1
    component_id: int = 1
    rates_hz: dict[str, float] | None = None
    pole_pairs: tuple[int, int, int, int] = (1, 1, 1, 1)
    rpm_noise_rad_s: float = 0.0
    seed: int = 0
    signing_key: bytes | None = None
    allow_remote: bool = False
    faults: FaultConfig = field(default_factory=FaultConfig)
    start_unix_s: float | None = None
    truth_rate_hz: float = 10.0
    perturb_fraction: float = 0.0
    """Recorded only: the vehicle flown was drawn within +-this of its profile
    (:mod:`uav_energy.sim.perturb`, seeded by ``seed``); 0 = the profile itself."""

    def __post_init__(self) -> None:
        if not (self.speed >= 0 and math.isfinite(self.speed)):
            raise InfeasibleError(
                f"--speed must be >= 0 (0 = as fast as possible), got {self.speed!r}"
            )
        if self.duration_s is not None and not self.duration_s > 0:
            raise InfeasibleError(f"--duration must be > 0 s, got {self.duration_s!r}")
        if not (math.isfinite(self.perturb_fraction) and 0 <= self.perturb_fraction <= 1):
            raise InfeasibleError(
                f"perturb fraction must be in [0, 1], got {self.perturb_fraction!r}"
            )


@dataclass
class SimSummary:
    sim_time_s: float
    wall_time_s: float
    empty_time_s: float | None
    consumed_charge_as: float
    frames_offered: int
    frames_sent: int
    received: int
    rejected_input: int
    foreign_target: int
    mission_uploads: int
    faults: dict[str, int]
    link: dict[str, Any]
    record: str | None
    vehicle_profile: dict[str, Any] = field(default_factory=dict)
    """The vehicle flown as a profile (:func:`uav_energy.model.params.to_profile_dict`: the
    TOML keys ``--profile`` loads, SI), with the pack count flown."""
    perturb_fraction: float = 0.0
    seed: int = 0
    disarm_time_s: float | None = None
    """On an empty pack: when the vehicle was on the ground with its rotors stopped."""
    mission_complete_time_s: float | None = None
    """When the last item of the mission flown completed (its last leg and hold done)."""
    mission_complete_charge_as: float | None = None
    """The charge drawn from all packs until then (discharge, before any DLC harvest)."""
    mission_incomplete_reason: str | None = None
    """Why the two above are null (the packs ran dry first, the run ended first); None
    when the mission completed."""
    mission_notes: tuple[str, ...] = ()
    """What the mission file holds that is not flown as written (set by the command)."""


EMPTY_TEXT = "battery empty: cannot hold thrust, descending"


def disarm_text(impact_speed_m_s: float) -> str:
    """The STATUSTEXT at disarm, on the ground (at most 50 bytes)."""
    return f"on the ground (hit at {impact_speed_m_s:.1f} m/s): disarmed"


PARAMS: dict[str, float] = {
    "SYSID_THISMAV": 1.0,
    "MOT_POLES": 2.0,
    "BATT_CAPACITY": 0.0,
    "BATT_MONITOR": 4.0,
}


class SyntheticVehicle:
    def __init__(
        self,
        vehicle: VehicleParams,
        mission: Mission,
        options: SimOptions | None = None,
        config: VehicleConfig | None = None,
        *,
        link: Link | None = None,
        items: Sequence[MissionItem] | None = None,
    ) -> None:
        """``items``: the mission file's own items (home in item 0), served to a ground
        station as they are, so a DO_JUMP or a DO_* keeps its seq and MISSION_CURRENT names
        the item flown; None: ``mission.to_items()`` (one waypoint item each)."""
        self.vehicle = vehicle
        self.config = config or VehicleConfig()
        self.engine = FlightEngine(vehicle, mission, options)
        c = self.config
        self.start_unix_s = time.time() if c.start_unix_s is None else c.start_unix_s
        self.link = link or Link(
            c.connect,
            source_system=c.system_id,
            source_component=c.component_id,
            allow_remote=c.allow_remote,
            signing_key=c.signing_key,
        )
        self.schedule = Schedule()
        if c.rates_hz:
            for name, hz in c.rates_hz.items():
                self.schedule.set_rate(name, hz, 0.0)
        self.encoder = TelemetryEncoder(
            vehicle,
            mission,
            start_unix_s=self.start_unix_s,
            pole_pairs=c.pole_pairs,
            rpm_noise_rad_s=c.rpm_noise_rad_s,
            seed=c.seed,
        )
        self.faults = FaultInjector(c.faults)
        served = list(items) if items else mission.to_items()
        self.encoder.serve(tuple(w.seq for w in mission.waypoints) if items else None, len(served))
        self.server = MissionServer(
            self._send,
            served,
            system_id=c.system_id,
            component_id=c.component_id,
            on_replaced=self._on_mission_uploaded,
        )
        self.writer: Any = None
        self._wire_parser = mavlink.MAVLink(None)
        self.received = 0
        self.foreign_target = 0
        self.mission_uploads = 0
        self._next_truth_s = 0.0
        self._params = dict(
            PARAMS,
            SYSID_THISMAV=float(c.system_id),
            # mAh from 100% to 0% of its remaining %, which is the available well's fill:
            # omega B (what a flight controller's capacity means: what it counts down)
            BATT_CAPACITY=vehicle.battery.splitting_factor * vehicle.battery.capacity_as / 3.6,
        )
        self.last_sample: TruthSample = self.engine.sample()

    # --- output -------------------------------------------------------------------------
    def unix_ns(self, t_s: float) -> int:
        return round((self.start_unix_s + t_s) * 1e9)

    def _send(self, msg: Any) -> None:
        frame = self.link.pack(msg)
        for out in self.faults.apply(frame, self.engine.t):
            self.link.write(out)
            if self.writer is not None:
                self._record_frame(out)

    def _record_frame(self, frame: bytes) -> None:
        """Record a frame as it went on the wire: the JSON comes from decoding the frame (so
        floats are the wire's float32, not the encoder's doubles)."""
        decoded = self._wire_parser.parse_buffer(frame) or []
        t_ns = self.unix_ns(self.engine.t)  # the sim is the publisher: its clock
        for m in decoded:
            self.writer.write_mavlink(frame, m, t_ns, publish_time_ns=t_ns)

    def _emit_due(self, s: TruthSample) -> None:
        for name in self.schedule.due(s.time_s):
            for msg in self.encoder.encode(name, s):
                self._send(msg)

    def _emit_events(self) -> None:
        for ev in self.engine.pop_events():
            if ev.kind == "reached":
                self._send(encode.mission_item_reached(self.encoder.item_seq(ev.index)))
            elif ev.kind == "current":
                self._send(self.encoder.mission_current(self.engine.sample()))
            elif ev.kind == "swap":
                self._send(encode.statustext(f"pack {ev.index + 1} now powers the flight", 5))
            elif ev.kind == "empty":
                self._send(encode.statustext(EMPTY_TEXT, mavlink.MAV_SEVERITY_CRITICAL))
            elif ev.kind == "disarmed":
                descent = self.engine.descent
                speed = 0.0 if descent is None else descent.impact_speed_m_s
                self._send(encode.statustext(disarm_text(speed), mavlink.MAV_SEVERITY_CRITICAL))

    def _record_truth(self, s: TruthSample, force: bool = False) -> None:
        if self.writer is None or self.config.truth_rate_hz <= 0:
            return
        if force or s.time_s >= self._next_truth_s - 1e-9:
            self._next_truth_s = s.time_s + 1.0 / self.config.truth_rate_hz
            t_ns = self.unix_ns(s.time_s)
            self.writer.write_json(
                TRUTH_STATE_TOPIC,
                "uav_energy.TruthState",
                TRUTH_SCHEMA,
                truth_payload(s),
                t_ns,
                publish_time_ns=t_ns,
            )

    # --- input --------------------------------------------------------------------------
    def _poll(self) -> None:
        now = time.monotonic()
        for rx in self.link.poll():
            self.received += 1
            self._handle(rx.msg, now)
        self.server.tick(now)

    def _handle(self, msg: Any, now: float) -> None:
        target = getattr(msg, "target_system", 0)
        if target not in (0, self.config.system_id):
            self.foreign_target += 1
            return
        kind = msg.get_type()
        if kind.startswith("MISSION_"):
            self.server.handle(msg, now)
        elif kind in ("COMMAND_LONG", "COMMAND_INT"):
            self._on_command(msg)
        elif kind == "PARAM_REQUEST_LIST":
            for i, (name, value) in enumerate(self._params.items()):
                self._send(encode.param_value(name, value, i, len(self._params)))
        elif kind == "PARAM_REQUEST_READ":
            names = list(self._params)
            pid = (
                msg.param_id.decode(errors="replace")
                if isinstance(msg.param_id, bytes)
                else str(msg.param_id)
            )
            name = (
                names[msg.param_index] if 0 <= msg.param_index < len(names) else pid.rstrip("\x00")
            )
            if name in self._params:
                self._send(
                    encode.param_value(name, self._params[name], names.index(name), len(names))
                )
        elif kind == "TIMESYNC" and msg.tc1 == 0:
            self._send(encode.timesync(self.unix_ns(self.engine.t), msg.ts1))

    def _on_command(self, msg: Any) -> None:
        cmd = int(msg.command)
        src_sys, src_comp = msg.get_srcSystem(), msg.get_srcComponent()
        result = mavlink.MAV_RESULT_ACCEPTED
        reply: list[Any] = []
        by_id = {v: k for k, v in MESSAGE_IDS.items()}
        if cmd == mavlink.MAV_CMD_REQUEST_MESSAGE:
            wanted = int(msg.param1)
            if wanted == mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
                reply = [encode.autopilot_version()]
            elif wanted == mavlink.MAVLINK_MSG_ID_HOME_POSITION:
                reply = [self._home_message()]
            elif wanted in by_id:
                reply = list(self.encoder.encode(by_id[wanted], self.last_sample))
            else:
                result = mavlink.MAV_RESULT_UNSUPPORTED
        elif cmd == mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            reply = [encode.autopilot_version()]
        elif cmd == mavlink.MAV_CMD_GET_HOME_POSITION:
            reply = [self._home_message()]
        elif cmd == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
            name = by_id.get(int(msg.param1))
            interval_us = float(msg.param2)
            if name is None:
                result = mavlink.MAV_RESULT_UNSUPPORTED
            else:
                if interval_us < 0:
                    hz = 0.0
                elif interval_us == 0:
                    hz = DEFAULT_RATES_HZ[name]
                else:
                    hz = 1e6 / interval_us
                self.schedule.set_rate(name, hz, self.engine.t)
        else:
            result = mavlink.MAV_RESULT_UNSUPPORTED
        self._send(encode.command_ack(cmd, result, src_sys, src_comp))
        for m in reply:  # the ACK first, then what was asked for
            self._send(m)

    def _home_message(self) -> Any:
        o = self.engine.mission.origin
        return encode.home_position(
            lat_deg=o.lat_deg,
            lon_deg=o.lon_deg,
            alt_amsl_m=o.alt_amsl_m,
            time_us=int(self.engine.t * 1e6),
        )

    def _on_mission_uploaded(self, items: list[MissionItem]) -> None:
        """Called by the mission server before it ACKs an upload: raising the project's
        error makes the ground station get MAV_MISSION_INVALID and keeps the old mission."""
        try:
            mission = Mission.from_items(items, template=self.engine.mission)
            self.engine.replace_mission(mission)
        except UavEnergyError as err:
            self._send(encode.statustext(f"mission refused: {err}"[:50], 3))
            raise
        self.mission_uploads += 1
        self.encoder.mission = mission
        self.encoder.serve(tuple(w.seq for w in mission.waypoints), len(items))
        self._send(encode.statustext(f"mission replaced: {len(mission.waypoints)} waypoints", 6))

    # --- loop ---------------------------------------------------------------------------
    def _end_time(self) -> float:
        if self.config.duration_s is not None:
            return self.config.duration_s
        disarm = self.engine.disarm_time_s
        return math.inf if disarm is None else disarm + self.config.tail_s

    def run(
        self,
        stop: threading.Event | None = None,
        progress: Callable[[TruthSample], None] | None = None,
        progress_every_s: float = 1.0,
    ) -> SimSummary:
        """Fly until the duration ends (or the vehicle is down on an empty pack plus the
        tail), or ``stop`` is set."""
        c = self.config
        wall0 = time.monotonic()
        events_since_poll = 0
        next_progress = 0.0
        self._emit_due(self.last_sample)
        while not (stop is not None and stop.is_set()):
            t_end = self._end_time()
            t_next = min(
                self.schedule.next_time(), self._next_truth_s if self.writer else math.inf, t_end
            )
            if t_next > self.engine.t:
                self.engine.advance(t_next - self.engine.t)
            s = self.engine.sample()
            self.encoder.accumulate(s)
            self.last_sample = s
            self._emit_events()
            self._emit_due(s)
            self._record_truth(s)
            if progress is not None and s.time_s >= next_progress:
                progress(s)
                next_progress = s.time_s + progress_every_s
            if s.time_s >= self._end_time() - 1e-9:
                break
            if c.speed > 0:
                self._pace(wall0, s.time_s / c.speed, stop)
            else:
                events_since_poll += 1
                if events_since_poll >= 50:
                    events_since_poll = 0
                    self._poll()
        for frame in self.faults.flush():
            self.link.write(frame)
        self._record_truth(self.last_sample, force=True)
        return self._summary(time.monotonic() - wall0)

    def _pace(self, wall0: float, target: float, stop: threading.Event | None) -> None:
        while True:
            self._poll()
            remaining = wall0 + target - time.monotonic()
            if remaining <= 0 or (stop is not None and stop.is_set()):
                return
            time.sleep(min(remaining, 0.01))

    def _summary(self, wall_s: float) -> SimSummary:
        s = self.last_sample
        st = self.link.stats
        done = self.engine.mission_complete
        return SimSummary(
            sim_time_s=s.time_s,
            wall_time_s=wall_s,
            empty_time_s=self.engine.empty_time_s,
            consumed_charge_as=s.consumed_charge_as,
            frames_offered=self.faults.stats.offered,
            frames_sent=st.frames_out,
            received=self.received,
            rejected_input=st.bad_data + st.bad_signature,
            foreign_target=self.foreign_target,
            mission_uploads=self.mission_uploads,
            faults=asdict(self.faults.stats),
            link=asdict(st),
            record=str(self.config.record) if self.config.record else None,
            vehicle_profile=self.flown_profile(),
            perturb_fraction=self.config.perturb_fraction,
            seed=self.config.seed,
            disarm_time_s=self.engine.disarm_time_s,
            mission_complete_time_s=None if done is None else done.time_s,
            mission_complete_charge_as=None if done is None else done.charge_as,
            mission_incomplete_reason=None if done is not None else self._incomplete_reason(),
        )

    def _incomplete_reason(self) -> str:
        """Why the mission flown did not complete: the packs ran dry first, or the run ended."""
        e = self.engine
        seg = e.current_segment
        doing = "flying to" if seg.kind == "leg" else "holding at"
        where = f"{doing} waypoint {seg.index + 1} of {len(e.mission.waypoints)}"
        if e.empty_time_s is not None:
            return f"the packs ran dry at {e.empty_time_s:.3f} s, {where}"
        d = self.config.duration_s
        if d is not None and e.t >= d - 1e-9:
            return f"the run ended at its duration, {d:g} s, {where}"
        return f"the run was stopped at {e.t:.3f} s, {where}"

    def flown_profile(self) -> dict[str, Any]:
        """The vehicle flown, as the profile mapping that reloads it (the pack count flown)."""
        flown = replace(self.vehicle, pack_count=len(self.engine.bank.packs))
        return to_profile_dict(flown)

    def write_truth_summary(self, summary: SimSummary) -> None:
        if self.writer is None:
            return
        payload = {
            "empty_time_s": summary.empty_time_s,
            "sim_time_s": summary.sim_time_s,
            "consumed_charge_as": summary.consumed_charge_as,
            "start_unix_ns": self.unix_ns(0.0),
            "mission": self.engine.mission.name,
            "vehicle": self.vehicle.name,
            "pack_count": len(self.engine.bank.packs),
            "current_mode": self.engine.options.current_mode,
            "vehicle_profile": summary.vehicle_profile,
            "perturb_fraction": summary.perturb_fraction,
            "seed": summary.seed,
            "disarm_time_s": summary.disarm_time_s,
            "mission_complete_time_s": summary.mission_complete_time_s,
            "mission_complete_charge_as": summary.mission_complete_charge_as,
            "mission_incomplete_reason": summary.mission_incomplete_reason,
        }
        t_ns = self.unix_ns(summary.sim_time_s)
        self.writer.write_json(
            TRUTH_SUMMARY_TOPIC,
            "uav_energy.TruthSummary",
            TRUTH_SUMMARY_SCHEMA,
            payload,
            t_ns,
            publish_time_ns=t_ns,
        )
