"""What the synthetic vehicle says, and when: truth samples -> MAVLink messages at set rates.

Rates are per message name in Hz (0 = off) and can be changed at run time by a ground
station with MAV_CMD_SET_MESSAGE_INTERVAL, as on a real autopilot.

Conventions on the wire:
- HEARTBEAT: armed until, on an empty pack, the vehicle is on the ground with its rotors
  stopped; from the empty instant on, MAV_STATE_EMERGENCY in LAND mode (it comes down).
- ESC_TELEMETRY_1_TO_4: rpm is mechanical rpm x ``pole_pairs`` (1 = mechanical, as
  ArduPilot sends; 7 = the eRPM of a 14-pole motor, saturating at 65535), current is the
  model's motor current i_r, voltage the pack voltage the ESC sees, totalcurrent its
  integral in mAh; ``rpm_noise_rad_s`` adds seeded Gaussian measurement noise.
- SYS_STATUS: the discharging pack; remaining % is the fill of the available well
  y1 / (omega B) (the pack is empty when y1 = 0, even with bound charge); current is the
  battery discharge current.
- BATTERY_STATUS: one per pack (battery_id = its index), each as its own BMS reports it:
  its voltage, its signed current (positive discharging), its remaining % as above, and its
  own coulomb counter: the net charge drawn from that pack since start (discharge minus
  the charge it received, so a pack being charged counts down) in mAh, and its net energy
  drawn. A multi-pack flight's consumed charge is the sum over its packs; no pack reports
  the flight's. time_remaining 0 (= not provided: predicting it is the monitor's job).
"""

from __future__ import annotations

import math
import random
from collections.abc import Iterator
from dataclasses import dataclass, field

from uav_energy.mavlink import encode
from uav_energy.missions.geo import enu_to_ned
from uav_energy.missions.mission import Mission
from uav_energy.model.hover import wind_speed_from_force_m_s
from uav_energy.model.kibam import KibamState
from uav_energy.model.params import VehicleParams
from uav_energy.model.voltage import available_fraction, cell_count
from uav_energy.sim.flight import PackTruth, TruthSample

DEFAULT_RATES_HZ: dict[str, float] = {
    "HEARTBEAT": 1.0,
    "SYS_STATUS": 2.0,
    "BATTERY_STATUS": 2.0,
    "ESC_TELEMETRY_1_TO_4": 10.0,
    "GLOBAL_POSITION_INT": 10.0,
    "LOCAL_POSITION_NED": 10.0,
    "ATTITUDE": 10.0,
    "MISSION_CURRENT": 1.0,
    "WIND": 1.0,
    "SYSTEM_TIME": 1.0,
}

MESSAGE_IDS = {
    "HEARTBEAT": 0,
    "SYS_STATUS": 1,
    "SYSTEM_TIME": 2,
    "ATTITUDE": 30,
    "LOCAL_POSITION_NED": 32,
    "GLOBAL_POSITION_INT": 33,
    "MISSION_CURRENT": 42,
    "BATTERY_STATUS": 147,
    "WIND": 168,
    "ESC_TELEMETRY_1_TO_4": 11030,
}


@dataclass
class Schedule:
    rates_hz: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_RATES_HZ))
    next_due_s: dict[str, float] = field(default_factory=dict)

    def set_rate(self, name: str, hz: float, now_s: float) -> None:
        self.rates_hz[name] = max(0.0, hz)
        self.next_due_s[name] = now_s

    def next_time(self) -> float:
        times = [self.next_due_s.get(n, 0.0) for n, r in self.rates_hz.items() if r > 0]
        return min(times) if times else math.inf

    def due(self, now_s: float) -> Iterator[str]:
        for name, rate in self.rates_hz.items():
            if rate <= 0:
                continue
            t = self.next_due_s.get(name, 0.0)
            if t <= now_s + 1e-9:
                # keep a fixed grid (no drift), skip missed slots
                period = 1.0 / rate
                k = max(1, math.floor((now_s - t) / period) + 1)
                self.next_due_s[name] = t + k * period
                yield name


class TelemetryEncoder:
    """Turns truth samples into the messages a ground station expects."""

    def __init__(
        self,
        vehicle: VehicleParams,
        mission: Mission,
        *,
        start_unix_s: float,
        pole_pairs: tuple[int, int, int, int] = (1, 1, 1, 1),
        rpm_noise_rad_s: float = 0.0,
        seed: int = 0,
    ) -> None:
        self.vehicle = vehicle
        self.mission = mission
        self.served_seqs: tuple[int, ...] | None = None
        """The seq of each waypoint among the mission items the vehicle serves (None: items
        1..N, as ``mission.to_items()`` numbers them)."""
        self.served_count: int | None = None
        """How many mission items the vehicle serves, home included (None: N + 1)."""
        self.start_unix_s = start_unix_s
        self.pole_pairs = pole_pairs
        self.rpm_noise_rad_s = rpm_noise_rad_s
        self.rng = random.Random(seed ^ 0x5EED)
        self.esc_count = 0
        self.esc_mah = [0.0, 0.0, 0.0, 0.0]
        self._last_t = 0.0

    def time_boot_ms(self, t_s: float) -> int:
        return round(t_s * 1000.0)

    def accumulate(self, s: TruthSample) -> None:
        """Integrate per-ESC consumed charge (call once per truth step)."""
        dt = s.time_s - self._last_t
        self._last_t = s.time_s
        for i, current in enumerate(s.rotor_currents_a):
            self.esc_mah[i] += current * dt / 3.6

    def fill_pct(self, pack: PackTruth) -> float:
        """Remaining %: the available well's fill y1 / (omega B) (model.voltage)."""
        state = KibamState(pack.available_charge_as, pack.bound_charge_as)
        return 100.0 * available_fraction(self.vehicle.battery, state)

    def encode(self, name: str, s: TruthSample) -> list[object]:
        ms = self.time_boot_ms(s.time_s)
        b = self.vehicle.battery
        active = s.packs[s.active_pack] if s.active_pack >= 0 else s.packs[0]
        if name == "HEARTBEAT":
            return [
                encode.heartbeat(
                    armed=s.armed,
                    active=s.phase != "empty",
                    emergency=s.phase == "empty",
                )
            ]
        if name == "SYS_STATUS":
            return [
                encode.sys_status(
                    voltage_v=active.voltage_v,
                    current_a=s.discharge_current_a,
                    remaining_pct=self.fill_pct(active),
                )
            ]
        if name == "BATTERY_STATUS":
            n = cell_count(b)
            out = []
            for i, p in enumerate(s.packs):
                out.append(
                    encode.battery_status(
                        battery_id=i,
                        cell_voltages_v=[p.voltage_v / n] * n,
                        current_a=-p.current_a,
                        consumed_mah=p.consumed_charge_as / 3.6,
                        consumed_energy_j=p.consumed_energy_j,
                        remaining_pct=self.fill_pct(p),
                        charging=p.current_a > 0,
                    )
                )
            return out
        if name == "ESC_TELEMETRY_1_TO_4":
            self.esc_count += 1
            speeds = [
                max(
                    0.0,
                    v
                    + (
                        self.rng.gauss(0.0, self.rpm_noise_rad_s)
                        if self.rpm_noise_rad_s and v > 0
                        else 0.0
                    ),
                )
                for v in s.rotor_speeds_rad_s
            ]
            return [
                encode.esc_telemetry_1_to_4(
                    speeds_rad_s=speeds,
                    currents_a=[max(0.0, i) for i in s.rotor_currents_a],
                    voltages_v=[active.voltage_v] * 4,
                    total_mah=self.esc_mah,
                    counts=[self.esc_count] * 4,
                    pole_pairs=self.pole_pairs,
                )
            ]
        east, north, up = s.position_m
        vn = enu_to_ned(s.velocity_m_s)
        if name == "GLOBAL_POSITION_INT":
            lat, lon, rel = self.mission.origin.to_global(east, north, up)
            return [
                encode.global_position_int(
                    time_boot_ms=ms,
                    lat_deg=lat,
                    lon_deg=lon,
                    alt_amsl_m=self.mission.origin.alt_amsl_m + rel,
                    rel_alt_m=rel,
                    vel_ned_m_s=vn,
                )
            ]
        if name == "LOCAL_POSITION_NED":
            return [
                encode.local_position_ned(
                    time_boot_ms=ms, pos_ned_m=enu_to_ned(s.position_m), vel_ned_m_s=vn
                )
            ]
        if name == "ATTITUDE":
            return [encode.attitude(time_boot_ms=ms, roll_rad=s.roll_rad, pitch_rad=s.pitch_rad)]
        if name == "MISSION_CURRENT":
            return [self.mission_current(s)]
        if name == "WIND":
            w = wind_speed_from_force_m_s(self.vehicle.airframe, s.wind_force_n)
            # WIND reports where the air moves; a force F_w pushes along the air's motion
            return [encode.wind(velocity_enu_m_s=[float(x) for x in w])]
        if name == "SYSTEM_TIME":
            return [
                encode.system_time(
                    time_unix_us=round((self.start_unix_s + s.time_s) * 1e6), time_boot_ms=ms
                )
            ]
        return []

    def serve(self, seqs: tuple[int, ...] | None, count: int | None) -> None:
        """Number MISSION_CURRENT / MISSION_ITEM_REACHED as the items served (see above)."""
        self.served_seqs, self.served_count = seqs, count

    def item_seq(self, index: int) -> int:
        """The seq, among the items served, of the item waypoint ``index`` comes from."""
        seqs = self.served_seqs
        if seqs is not None and 0 <= index < len(seqs):
            return seqs[index]
        return index + 1

    def mission_current(self, s: TruthSample) -> object:
        total = self.served_count or len(self.mission.waypoints) + 1
        done = s.phase in ("loiter", "empty")
        return encode.mission_current(
            seq=self.item_seq(s.target_index), total=total, active=not done
        )
