"""Across a dropout in the rotor data the packs are charged with the averaged load from the
stale threshold on, however finely the gap is cut by idle prediction ticks (a live monitor
ticks every 0.1 s while nothing arrives)."""

from __future__ import annotations

import pytest

from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.samples import RotorSample

T0 = 1_800_000_000 * 10**9
MS = 1_000_000


def _flown(ticks_during_gap: bool) -> tuple[EnergyMonitor, float, float, float]:
    mon = EnergyMonitor(MonitorConfig())
    t = T0
    # 20 s at 50 Hz alternating between two hover-ish speeds: the averaged load is well
    # below the load of the last sample (the high one)
    for k in range(1000):
        mon.update(RotorSample(t, 1, 0, (900.0 if k % 2 == 0 else 1000.0,) * 4))
        t += 20 * MS
    t -= 20 * MS
    last_a, averaged_a = mon.discharge_a, mon.load.value
    before = mon.consumed_model_as
    gap_end = t + 10_000 * MS
    if ticks_during_gap:
        for k in range(1, 100):
            mon.tick(t + k * 100 * MS)
    mon.update(RotorSample(gap_end, 1, 0, (950.0,) * 4))
    return mon, mon.consumed_model_as - before, last_a, averaged_a


@pytest.mark.parametrize("ticks", [False, True], ids=["no ticks", "idle ticks every 0.1 s"])
def test_a_dropout_is_charged_at_the_averaged_load_after_the_stale_threshold(ticks: bool) -> None:
    mon, drawn, last_a, averaged_a = _flown(ticks)
    hold = mon.config.stale_after_s["rotors"]
    assert last_a > averaged_a * 1.05  # the two choices differ enough to tell apart
    # (the averaged load also takes in the held second: within 1% of this)
    expected = last_a * hold + averaged_a * (10.0 - hold)
    assert drawn == pytest.approx(expected, rel=1e-2)
    assert drawn < 0.99 * last_a * 10.0  # not the last sample's load held over the gap


def test_idle_ticks_do_not_change_what_a_dropout_costs() -> None:
    _, with_ticks, _, _ = _flown(True)
    _, without, _, _ = _flown(False)
    assert with_ticks == pytest.approx(without, rel=2e-3)


def test_a_total_silence_is_charged_as_the_battery_counter_says_once_it_reports():
    """A log paused while the vehicle was disarmed (ArduPilot logs only while armed): 20 s
    with no data at all. The averaged load is all the monitor has while it lasts; the
    flying pack's counter, when it reports again, says the gap drew 5 A s, and the pack
    gets back what was charged beyond that."""
    from uav_energy.samples import BatterySample

    nan = float("nan")
    mon = EnergyMonitor(MonitorConfig(pack_count=1, adapt=False))
    q, t = 0.0, T0
    for k in range(500):  # 10 s at 50 Hz, battery at 5 Hz with a counter that follows
        t = T0 + k * 20 * MS
        mon.update(RotorSample(t, 1, 0, (950.0,) * 4))
        if k % 10 == 0:
            q = mon.consumed_model_as
            mon.update(BatterySample(t + MS, 1, 0, 15.0, mon.discharge_a, q, nan, nan))
    load = mon.load.value
    before = mon.consumed_model_as
    gap_end = t + 20_000 * MS
    for k in range(1, 200):
        mon.tick(t + k * 100 * MS)  # live ticks: the averaged load is charged meanwhile
    assert mon.consumed_model_as - before > 10.0 * load  # provisional
    q_end = before + 5.0  # what the counter says the gap drew
    mon.update(BatterySample(gap_end, 1, 0, 15.0, 0.0, q_end, nan, nan))
    assert mon.consumed_model_as == pytest.approx(q_end, abs=1.0)
    assert any(a.kind == "gap_counter" for a in mon.alerts)
