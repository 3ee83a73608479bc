"""Rung 2 of the load ladder: rotor speeds from the motor commands (SERVO_OUTPUT_RAW) and the
battery voltage, through the profile's DC motor at steady state."""

from __future__ import annotations

import math

import pytest

from uav_energy.estimator import load_source as rung
from uav_energy.estimator.command_speeds import CommandSpeeds
from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.mavlink.decode import Decoder
from uav_energy.mavlink.dialect import mavlink
from uav_energy.model.motor import rotor_voltage_v, steady_speed_rad_s
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.samples import BatterySample, MotorCommandSample, ParamSample, RotorSample

MOTOR = PHANTOM2_E300.motor
T0 = 1_800_000_000 * 10**9
MS = 1_000_000
NAN = math.nan


@pytest.mark.parametrize("speed", [200.0, 600.0, 900.0, 1400.0])
def test_the_steady_speed_inverts_the_motors_voltage_at_that_speed(speed):
    e = float(rotor_voltage_v(MOTOR, speed))
    assert steady_speed_rad_s(MOTOR, e) == pytest.approx(speed, rel=1e-9)


def test_a_voltage_below_what_friction_needs_leaves_the_rotor_at_rest():
    e_friction = MOTOR.resistance_ohm * MOTOR.friction_torque_n_m / MOTOR.torque_constant_n_m_a
    assert steady_speed_rad_s(MOTOR, 0.99 * e_friction) == 0.0
    assert steady_speed_rad_s(MOTOR, 0.0) == 0.0
    assert steady_speed_rad_s(MOTOR, 1.01 * e_friction) > 0.0


def _cmd(pwm: tuple[float, ...], port: int = 0, t: int = T0) -> MotorCommandSample:
    return MotorCommandSample(t, 1, port, pwm)


def test_duty_is_read_on_the_vehicles_pwm_range_and_motor_outputs():
    c = CommandSpeeds(MOTOR)
    for n, fn in ((5, 33), (6, 34), (7, 35), (8, 36), (1, 0)):
        c.observe_param(f"SERVO{n}_FUNCTION", fn)
    c.observe_param("MOT_PWM_MIN", 1100)
    c.observe_param("MOT_PWM_MAX", 1900)
    assert c.motor_outputs() == (5, 6, 7, 8)
    pwm = (1500.0,) * 4 + (1100.0, 1300.0, 1500.0, 1900.0)
    got = c.speeds(_cmd(pwm), 16.0)
    expected = tuple(steady_speed_rad_s(MOTOR, d * 16.0) for d in (0.0, 0.25, 0.5, 1.0))
    assert got == pytest.approx(expected, rel=1e-12)
    assert got[0] == 0.0  # at the minimum: not turning
    assert "MOT_PWM_MIN/MOT_PWM_MAX" in c.describe()


def test_arducopter_falls_back_to_the_throttle_channel_range_when_mot_pwm_is_zero():
    c = CommandSpeeds(MOTOR)
    for name, v in (("MOT_PWM_MIN", 0), ("MOT_PWM_MAX", 0), ("RC3_MIN", 982), ("RC3_MAX", 2006)):
        c.observe_param(name, v)
    assert c.pwm_range_us() == (982.0, 2006.0, "RC3_MIN/RC3_MAX")
    assert CommandSpeeds(MOTOR).pwm_range_us() == (1000.0, 2000.0, "default 1000-2000 us")


def test_a_port_without_the_motors_gives_no_speeds():
    c = CommandSpeeds(MOTOR)
    assert c.speeds(_cmd((1500.0,) * 8, port=1), 16.0) is None  # outputs 9-16
    assert c.speeds(_cmd((1500.0, NAN, 1500.0, 1500.0)), 16.0) is None  # output 2 unused


def test_px4_uavcan_escs_take_the_raw_command_of_the_port_that_carries_it():
    """UAVCAN_ENABLE >= 3: the motors take the UAVCAN ESC raw command 0..8191 (duty raw/8191)
    on the UAVCAN driver's port, known by outputs no PWM pulse reaches; the PWM ports drive
    no motors (in the real PX4 log: port 0 all zero, port 1 raw 2457-6158, port 2 aux PWM)."""
    c = CommandSpeeds(MOTOR)
    c.observe_param("UAVCAN_ENABLE", 3)
    assert c.speeds(_cmd((1450.0, 1008.0, 1000.0, 1500.0), port=2), 22.0) is None
    assert c.speeds(_cmd((NAN,) * 4, port=1), 22.0) is None  # disarmed: not yet known
    raw = (4096.0, 2457.0, 6158.0, 8191.0, 4095.5, 4095.5)
    got = c.speeds(_cmd(raw, port=1), 22.0)
    expected = tuple(steady_speed_rad_s(MOTOR, x / 8191 * 22.0) for x in raw[:4])
    assert got == pytest.approx(expected, rel=1e-12)
    assert c.uavcan_port == 1 and "port 1" in c.describe() and "UAVCAN" in c.describe()
    assert c.speeds(_cmd((1500.0,) * 4, port=0), 22.0) is None
    # 0 on the bus (NaN here) is the stop command once the port is known
    assert c.speeds(_cmd((NAN, 4096.0, 4096.0, 4096.0), port=1), 22.0)[0] == 0.0


def test_uavcan_enable_below_3_keeps_the_pwm_reading():
    c = CommandSpeeds(MOTOR)
    c.observe_param("UAVCAN_ENABLE", 2)  # sensors only
    assert c.speeds(_cmd((1500.0,) * 4), 16.0) == pytest.approx(
        [steady_speed_rad_s(MOTOR, 8.0)] * 4
    )


def test_the_monitor_flies_on_the_commands_and_says_so():
    mon = EnergyMonitor(MonitorConfig(pack_count=1, adapt=False))
    mon.update(ParamSample(T0, 1, "PWM_MIN", 1000.0))
    mon.update(ParamSample(T0, 1, "PWM_MAX", 2000.0))
    for k in range(300):
        t = T0 + k * 20 * MS
        if k % 10 == 0:
            mon.update(BatterySample(t, 1, 0, 15.0, 20.0, NAN, NAN, NAN))
        mon.update(_cmd((1600.0,) * 4, t=t + MS))
    assert mon.latest.load_source == rung.COMMANDS
    v = steady_speed_rad_s(MOTOR, 0.6 * 15.0)
    assert mon.speeds == pytest.approx([v] * 4, rel=1e-12)
    # ESC rpm, once it flows, is the better rung
    mon.update(RotorSample(T0 + 7 * 10**9, 1, 0, (500.0,) * 4, source="ESC_STATUS"))
    mon.update(_cmd((1600.0,) * 4, t=T0 + 7 * 10**9 + 10 * MS))
    assert mon.load_source == rung.ESC_RPM and mon.speeds == [500.0] * 4


def test_rotor_source_commands_ignores_the_esc_rpm():
    mon = EnergyMonitor(MonitorConfig(pack_count=1, rotor_source="commands"))
    mon.update(RotorSample(T0, 1, 0, (500.0,) * 4, source="ESC_STATUS"))
    mon.update(_cmd((1500.0,) * 4, t=T0 + MS))
    assert mon.load_source == rung.COMMANDS
    assert mon.speeds == pytest.approx([steady_speed_rad_s(MOTOR, 0.5 * 11.1)] * 4)


def test_servo_output_raw_decodes_to_a_motor_command_sample():
    mav = mavlink.MAVLink(None, srcSystem=3)
    msg = mavlink.MAVLink_servo_output_raw_message(
        123, 1, 1100, 1200, 0, 1400, 1500, 1600, 1700, 1800, 1900, 2000, 0, 0, 0, 0, 0, 0
    )
    msg.pack(mav)
    (s,) = Decoder().decode(msg, T0)
    assert isinstance(s, MotorCommandSample) and s.port == 1 and s.system_id == 3
    assert s.pwm_us[:2] == (1100.0, 1200.0) and math.isnan(s.pwm_us[2])
    assert len(s.pwm_us) == 16 and math.isnan(s.pwm_us[-1])


def test_imu_messages_decode_to_the_specific_force_in_m_s2():
    from uav_energy.mavlink import encode
    from uav_energy.samples import ImuSample

    mav = mavlink.MAVLink(None, srcSystem=2)
    hi = encode.highres_imu(time_usec=5, accel_m_s2=(0.5, -0.25, -9.75))
    hi.pack(mav)
    (s,) = Decoder().decode(hi, T0)
    assert isinstance(s, ImuSample) and s.specific_force_m_s2 == pytest.approx((0.5, -0.25, -9.75))
    sc = mavlink.MAVLink_scaled_imu_message(5, 100, -50, -1000, 0, 0, 0, 0, 0, 0, 0)
    sc.pack(mav)
    (s2,) = Decoder().decode(sc, T0)
    assert s2.specific_force_m_s2 == pytest.approx((0.980665, -0.4903325, -9.80665))
