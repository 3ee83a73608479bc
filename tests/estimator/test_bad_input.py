"""Bad input reaches no prediction as NaN or a stale number: it is counted and reported."""

from __future__ import annotations

import math

import pytest

from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.mavlink.decode import Decoder
from uav_energy.mavlink.dialect import mavlink
from uav_energy.samples import RotorSample

T0 = 1_800_000_000 * 10**9
HOVER = 956.26
RPM_PER_RAD_S = 60 / (2 * math.pi)


def esc(rpm, current=(2400, 2400, 2400, 2400)):
    return mavlink.MAVLink_esc_telemetry_1_to_4_message(
        [0] * 4, [1200] * 4, list(current), [0] * 4, list(rpm), [1] * 4
    )


def feed(mon, dec, msgs, start_ns=T0, step_ns=100_000_000):
    preds = []
    for k, m in enumerate(msgs):
        for s in dec.decode(m, start_ns + k * step_ns):
            e = mon.update(s)
            if e is not None:
                preds.append(e.prediction)
    return preds


def all_finite(p):
    return not p.nan_fields()


def test_unknown_and_absurd_rpm_never_reach_a_prediction_as_nan():
    dec, mon = Decoder(), EnergyMonitor(MonitorConfig())
    good = round(HOVER * RPM_PER_RAD_S)
    msgs = [esc([good] * 4)] * 20 + [esc([65535, good, 65535, good])] * 10 + [esc([60000] * 4)] * 10
    preds = feed(mon, dec, msgs)
    assert preds and all(all_finite(p) for p in preds)
    assert mon.counters.unknown_rotor_values >= 20 + 40
    assert any("implausible" in k for k in dec.rejects)
    # the last good speeds are held, not replaced by garbage
    assert preds[-1].battery_current_a == pytest.approx(preds[15].battery_current_a, rel=1e-6)


@pytest.mark.parametrize("pole_pairs", [1, 7])
def test_an_absurd_rpm_after_an_unknown_one_is_still_rejected(pole_pairs):
    """ESC_TELEMETRY speeds: the unknown sentinel and an implausible rpm in the same
    message each become NaN (the absurd one counted), the plausible ones convert with the
    pole pairs."""
    dec = Decoder(pole_pairs=pole_pairs)
    (s,) = dec.decode(esc([65535, 60000 * pole_pairs, 9000 * pole_pairs, 0]), T0)
    assert math.isnan(s.speeds_rad_s[0]) and math.isnan(s.speeds_rad_s[1])
    assert s.speeds_rad_s[2] == pytest.approx(9000 * 2 * math.pi / 60)
    assert s.speeds_rad_s[3] == 0.0
    assert sum(n for k, n in dec.rejects.items() if "implausible" in k) == 1


def test_nan_and_negative_speeds_from_esc_status_are_rejected():
    dec, mon = Decoder(), EnergyMonitor(MonitorConfig())
    msg = mavlink.MAVLink_esc_status_message(
        0, 0, [9131, -9131, 9131, 9131], [22.0] * 4, [float("nan")] * 4
    )
    samples = dec.decode(msg, T0)
    speeds = samples[0].speeds_rad_s
    assert speeds[1] == pytest.approx(speeds[0])  # reverse rotation: same mechanical speed
    assert all(math.isnan(c) for c in samples[0].currents_a)
    mon.update(RotorSample(T0, 1, 0, (float("nan"), -5.0, float("inf"), 900.0)))
    assert mon.counters.unknown_rotor_values == 2  # NaN and inf


def test_battery_sentinels_become_unknown_not_zero():
    dec = Decoder()
    m = mavlink.MAVLink_battery_status_message(
        0, 0, 0, 32767, [65535] * 10, -1, -1, -1, -1, 0, 0, [0] * 4, 0, 0
    )
    (b,) = dec.decode(m, T0)
    assert all(
        math.isnan(x)
        for x in (
            b.voltage_v,
            b.current_a,
            b.consumed_as,
            b.consumed_energy_j,
            b.remaining_fraction,
        )
    )
    s = mavlink.MAVLink_sys_status_message(0, 0, 0, 0, 65535, -1, -1, 0, 0, 0, 0, 0, 0)
    (b2,) = dec.decode(s, T0)
    assert math.isnan(b2.voltage_v) and math.isnan(b2.current_a)


def test_timestamps_that_jump_backwards_are_counted_and_skipped():
    dec, mon = Decoder(), EnergyMonitor(MonitorConfig())
    good = round(HOVER * RPM_PER_RAD_S)
    feed(mon, dec, [esc([good] * 4)] * 30)
    consumed = mon.consumed_model_as
    feed(mon, dec, [esc([good] * 4)] * 5, start_ns=T0 - 10**10)
    assert mon.counters.time_backwards == 5
    assert mon.consumed_model_as == consumed


def test_a_stream_that_stops_is_marked_stale_and_then_recovers():
    dec, mon = Decoder(), EnergyMonitor(MonitorConfig())
    good = round(HOVER * RPM_PER_RAD_S)
    feed(mon, dec, [esc([good] * 4)] * 30)
    e = mon.tick(T0 + 30 * 100_000_000 + 3 * 10**9)
    assert e is not None
    p = e.prediction
    assert p and "rotors" in p.stale and p.data_status.startswith("stale")
    preds = feed(mon, dec, [esc([good] * 4)] * 5, start_ns=T0 + 34 * 10**9)
    assert preds[-1].stale == () or "rotors" not in preds[-1].stale


def test_frames_from_another_system_never_mix_into_the_state():
    mon = EnergyMonitor(MonitorConfig(system_id=1))
    mon.update(RotorSample(T0, 7, 0, (2000.0,) * 4))
    assert mon.counters.foreign_system == 1 and "rotors" not in mon.last_seen_ns


def test_nan_fields_names_a_nan_in_a_field_or_a_band_end():
    """The NaN check the other tests rely on sees a NaN where export_dict would write null."""
    import dataclasses

    from uav_energy.estimator.prediction import Band

    dec, mon = Decoder(), EnergyMonitor(MonitorConfig())
    good = round(HOVER * RPM_PER_RAD_S)
    p = feed(mon, dec, [esc([good] * 4)] * 30)[-1]
    assert p.nan_fields() == []
    bad = dataclasses.replace(
        p, battery_current_a=math.nan, remaining_flight_time_band_s=Band(1.0, math.nan)
    )
    assert bad.nan_fields() == ["remaining_flight_time_band_s_high", "battery_current_a"]
    assert bad.export_dict()["battery_current_a"] is None  # what the old checks looked at


def test_a_mission_item_that_is_no_item_is_counted_not_raised():
    """A MISSION_ITEM at latitude 512 deg (found by the wire-decoder property test) made
    the decoder raise MissionError, which ended a replay or a live run; it is a counted
    reject now, and the next good message still decodes."""
    dec = Decoder()
    bad = mavlink.MAVLink_mission_item_message(1, 1, 0, 0, 16, 0, 1, 0, 0, 0, 0, 512.0, 0.0, 50.0)
    assert dec.decode(bad, T0) == []
    assert dec.rejects == {"MISSION_ITEM: malformed (MissionError)": 1}
    good = mavlink.MAVLink_mission_item_message(1, 1, 0, 0, 16, 0, 1, 0, 0, 0, 0, 45.0, 7.0, 50.0)
    (s,) = dec.decode(good, T0)
    assert s.item.seq == 0


def test_a_home_position_that_cannot_be_used_is_counted_not_dropped_silently():
    from uav_energy.samples import HomeSample

    mon = EnergyMonitor(MonitorConfig())
    mon.update(HomeSample(T0, 1, 512.0, 0.0, 10.0))  # latitude 512 deg
    assert mon.route.rejects == {"unusable home position": 1}
