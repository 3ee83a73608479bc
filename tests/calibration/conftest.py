"""Logs for the calibration tests: a simulator flight with a non-default motor (recorded to
MCAP as a user's log would be), and small synthetic logs that must be refused."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from uav_energy.logfile.writer import LogWriter
from uav_energy.missions import load_mission
from uav_energy.missions.waypoint import Waypoint
from uav_energy.model.params import PHANTOM2_E300, VehicleParams
from uav_energy.sim.flight import SimOptions, TruthSample
from uav_energy.sim.telemetry import TelemetryEncoder
from uav_energy.sim.vehicle import SyntheticVehicle, VehicleConfig

ROOT = Path(__file__).resolve().parents[2]
LOGS = ROOT.parent / "shared" / "logs"
PX4_LOG = LOGS / "px4_v1.9_uavcan_quad_esc_rpm_auterion.ulg"
DATAFLASH_LOG = LOGS / "ardupilot_copter3.6.7_quad_mission_battery_discuss39722.bin"
START_UNIX_S = 1_800_000_000.0
DISCARD = "udpout:127.0.0.1:9"

# Table I with R, T_f, kappa_0 and D_f changed by 15-20%
BASE_MOTOR = PHANTOM2_E300.motor
TRUTH = replace(
    PHANTOM2_E300,
    name="sim-truth",
    motor=replace(
        BASE_MOTOR,
        resistance_ohm=BASE_MOTOR.resistance_ohm * 1.20,
        friction_torque_n_m=BASE_MOTOR.friction_torque_n_m * 1.15,
        drag_coefficient_n_m_s2_rad2=BASE_MOTOR.drag_coefficient_n_m_s2_rad2 * 0.80,
        viscous_damping_n_m_s_rad=BASE_MOTOR.viscous_damping_n_m_s_rad * 1.15,
    ),
)
MOTOR_LAG_S = 0.3
"""A first-order motor lag makes the rotor speed sweep between the six-stage levels."""
PHYSICS_DT_S = 0.002


def calibration_mission():
    """The paper's leg w_I -> w_D, then three more legs with holds (no comm load: the
    power balance then has no hidden term)."""
    paper = load_mission("paper")
    waypoints = (
        Waypoint(paper.waypoints[0].position_m, hold_s=10.0, comm_power_w=0.0),
        Waypoint((120.0, 60.0, 70.0), hold_s=5.0, comm_power_w=0.0),
        Waypoint((150.0, 40.0, 90.0), hold_s=5.0, comm_power_w=0.0),
        Waypoint((100.0, 50.0, 50.0), hold_s=5.0, comm_power_w=0.0),
    )
    return replace(
        paper, name="calibration-test", waypoints=waypoints, comm_power_w=0.0, dlc_source_m=None
    )


class ScaledBatterySensor(TelemetryEncoder):
    """The simulator's telemetry with a mis-scaled battery current sensor: every current the
    vehicle reports of its packs (BATTERY_STATUS, SYS_STATUS, and the coulomb counters that
    integrate it) is ``scale`` times the truth, as a wrong current-sensor scale makes it;
    the ESCs still report their own currents right."""

    def __init__(self, *args: Any, scale: float, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.scale = scale

    def encode(self, name: str, s: TruthSample) -> list[object]:
        if name in ("BATTERY_STATUS", "SYS_STATUS"):
            k = self.scale
            packs = tuple(
                replace(p, current_a=k * p.current_a, consumed_charge_as=k * p.consumed_charge_as)
                for p in s.packs
            )
            s = replace(s, packs=packs, discharge_current_a=k * s.discharge_current_a)
        return super().encode(name, s)


def record_sim_log(
    path: Path,
    vehicle: VehicleParams,
    *,
    duration_s: float,
    current_mode: str = "power_balance",
    esc_rate_hz: float = 50.0,
    battery_current_scale: float = 1.0,
) -> Path:
    """A deterministic simulator recording (as tools/make_replay_logs.py makes them);
    ``battery_current_scale`` != 1 mis-scales the battery current sensor
    (:class:`ScaledBatterySensor`)."""
    mission = calibration_mission()
    options = SimOptions(
        physics_dt_s=PHYSICS_DT_S,
        motor_lag_s=MOTOR_LAG_S,
        current_mode=current_mode,  # type: ignore[arg-type]
        gust_amplitude_n=1.5,
        gust_period_s=6.0,
        seed=0,
    )
    sim = SyntheticVehicle(
        vehicle,
        mission,
        options,
        VehicleConfig(
            connect=DISCARD,
            speed=0.0,
            duration_s=duration_s,
            start_unix_s=START_UNIX_S,
            seed=0,
            rates_hz={"ESC_TELEMETRY_1_TO_4": esc_rate_hz},
        ),
    )
    if battery_current_scale != 1.0:
        e = sim.encoder
        sim.encoder = ScaledBatterySensor(
            e.vehicle,
            e.mission,
            start_unix_s=e.start_unix_s,
            pole_pairs=e.pole_pairs,
            rpm_noise_rad_s=e.rpm_noise_rad_s,
            seed=0,
            scale=battery_current_scale,
        )
    meta = {"mission": mission.name, "vehicle": vehicle.name}
    with LogWriter(path, source="tests/calibration", metadata=meta, clock=lambda: 0) as writer:
        sim.writer = writer
        sim.write_truth_summary(sim.run())
    sim.link.close()
    return path


@pytest.fixture(scope="session")
def sim_log(tmp_path_factory) -> Path:
    """60 s at 50 Hz ESC telemetry, power-balance battery current, non-default motor."""
    out = tmp_path_factory.mktemp("sim") / "sim_calibration.mcap"
    return record_sim_log(out, TRUTH, duration_s=60.0)


def write_synthetic_log(
    path: Path,
    duration_s: float,
    rate_hz: float,
    *,
    rpm: Callable[[float], float],
    esc_current_a: float | None,
    battery: bool,
    rpm_message: str = "ESC_TELEMETRY_1_TO_4",
) -> Path:
    """A log of ESC (or RPM) and BATTERY_STATUS messages with a given rpm(t)."""
    from uav_energy.mavlink.recorder import FrameRecorder

    t0 = int(START_UNIX_S * 1e9)
    with LogWriter(path, source="tests/calibration", clock=lambda: 0) as writer:
        rec = FrameRecorder(writer)
        n = int(duration_s * rate_hz)
        for k in range(n):
            t = k / rate_hz
            t_ns = t0 + round(t * 1e9)
            r = float(rpm(t))
            if rpm_message == "RPM":
                rec.emit("RPM", t_ns, rpm1=r, rpm2=r)
            else:
                cur = 65535 if esc_current_a is None else round(esc_current_a * 100)
                rec.emit(
                    "ESC_TELEMETRY_1_TO_4",
                    t_ns,
                    temperature=[0] * 4,
                    voltage=[1200] * 4,
                    current=[cur] * 4,
                    totalcurrent=[0] * 4,
                    rpm=[round(r)] * 4,
                    count=[k % 65536] * 4,
                )
            if battery and k % max(1, round(rate_hz / 2)) == 0:
                rec.emit(
                    "BATTERY_STATUS",
                    t_ns,
                    id=0,
                    battery_function=0,
                    type=1,
                    temperature=32767,
                    voltages=[4000, 4000, 4000] + [65535] * 7,
                    current_battery=9000,
                    current_consumed=round(90 * t / 3.6),
                    energy_consumed=-1,
                    battery_remaining=100,
                )
    return path


def hover_rpm(t: float) -> float:
    return 9000.0 + 0.0 * t


def varying_rpm(t: float) -> float:
    return 9000.0 + 1500.0 * math.sin(2 * math.pi * t / 7.0)
