"""The monitor in the power balance draws the rotors' power at a pack voltage: the one the
vehicle measures, else its own KiBaM's (model.power_balance's divisor, as the simulator's),
not the nominal 11.1 V."""

from __future__ import annotations

import dataclasses
import math

import pytest

from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.model import hover
from uav_energy.model.kibam import KibamState
from uav_energy.model.motor import rotor_power_w
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.samples import BatterySample, RotorSample

NAN = math.nan

V = PHANTOM2_E300
T0 = 1_800_000_000 * 10**9
V_H = float(
    hover.hover_rotor_speed_rad_s(V.airframe, hover.external_force_n(V.airframe, (0, 0, 0)))
)
POWER_W = 4 * float(rotor_power_w(V.motor, V_H))


def _current_at(mode: str, state_of_charge: float) -> float:
    mon = EnergyMonitor(MonitorConfig(current_mode=mode))  # type: ignore[arg-type]
    bank = mon.bank
    first = dataclasses.replace(bank.packs[0], state=KibamState.full(V.battery, state_of_charge))
    mon.bank = dataclasses.replace(bank, packs=(first, *bank.packs[1:]))
    mon.update(RotorSample(T0, 1, 0, (V_H,) * 4))
    return mon.discharge_a


@pytest.mark.parametrize(("state_of_charge", "volts"), [(1.0, 12.6), (0.5, 11.25), (0.2, 10.44)])
def test_unmeasured_the_power_balance_divides_by_the_model_packs_open_circuit_voltage(
    state_of_charge, volts
):
    # at equilibrium y1 / (omega B) is the state of charge: 3 x (3.3 + 0.9 soc) V
    expected = POWER_W / volts + V.avionics.current_a
    assert _current_at("power_balance", state_of_charge) == pytest.approx(expected, rel=1e-12)


def test_the_papers_accounting_does_not_depend_on_the_packs_voltage():
    assert _current_at("paper", 0.2) == pytest.approx(_current_at("paper", 1.0), rel=1e-15)


@pytest.mark.parametrize("volts", [12.3, math.nan])
def test_current_only_the_power_balance_scales_the_hover_power_at_the_packs_voltage(volts):
    """The measured current flows at the pack's voltage (the measured one, else the model
    pack's): the model's hover current it is scaled against is the hover power at it."""
    mon = EnergyMonitor(MonitorConfig(pack_count=1, current_mode="power_balance"))
    for k in range(251):  # 50 s of reports at 5 Hz, 120 A
        mon.update(BatterySample(T0 + k * 200_000_000, 1, 0, volts, 120.0, NAN, NAN, NAN))
    at = volts if math.isfinite(volts) else mon.model_pack_voltage_v()
    assert at is not None and 10.0 < at < 12.6
    i_hover = POWER_W / at + V.avionics.current_a
    assert mon.current_scale() == pytest.approx(mon.load.value / i_hover, rel=1e-12)
