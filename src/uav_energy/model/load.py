"""Battery load from the rotors and the radio (Section IV, i_dis = i_cont + i_comm).

Two modes, because with Table I the motor terminal voltage at hover (~14.8 V) exceeds
the 11.1 V pack and the paper's sum of phase currents is not what the pack delivers:

- ``"paper"``: i_dis = sum_r i_r + P_U / e_tr (motor phase currents, eq. current);
- ``"power_balance"``: i_dis = (sum_r e_r i_r + P_U) / V_pack (energy conservation through
  ideal ESCs), with V_pack the measured pack voltage or e_nom.

In both, the avionics current (``VehicleParams.avionics``, 0 in the paper) is added: what
the rest of the vehicle draws from the pack.

Charging from DLC: the pack accepts i_ch = min(P0, P_ch) / e_nom (constant-current phase).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uav_energy.model.motor import current_regressors, rotor_current_a, rotor_power_w
from uav_energy.model.params import VehicleParams

CurrentMode = Literal["paper", "power_balance"]
CURRENT_MODES: tuple[CurrentMode, ...] = ("paper", "power_balance")

FloatArray = NDArray[np.float64]


def check_current_mode(mode: str) -> CurrentMode:
    if mode not in CURRENT_MODES:
        from uav_energy.errors import ParameterError

        raise ParameterError(
            "current_mode", f"must be one of {', '.join(CURRENT_MODES)}, got {mode!r}"
        )
    return mode  # type: ignore[return-value,unused-ignore]


def discharge_current_a(
    vehicle: VehicleParams,
    rotor_speeds_rad_s: ArrayLike,
    rotor_accels_rad_s2: ArrayLike = 0.0,
    comm_power_w: ArrayLike = 0.0,
    mode: CurrentMode = "paper",
    pack_voltage_v: ArrayLike | None = None,
) -> FloatArray:
    """i_dis for rotor speeds of shape (..., n_rotors); the last axis is summed."""
    v = np.asarray(rotor_speeds_rad_s, dtype=float)
    a = np.asarray(rotor_accels_rad_s2, dtype=float)
    return battery_current_from_rotors_a(
        vehicle,
        rotor_current_a(vehicle.motor, v, a),
        rotor_power_w(vehicle.motor, v, a),
        comm_power_w,
        mode,
        pack_voltage_v,
    )


def battery_current_from_rotors_a(
    vehicle: VehicleParams,
    rotor_currents_a: ArrayLike,
    rotor_powers_w: ArrayLike,
    comm_power_w: ArrayLike = 0.0,
    mode: CurrentMode = "paper",
    pack_voltage_v: ArrayLike | None = None,
) -> FloatArray:
    """i_dis from per-rotor currents and powers already computed (last axis = rotors)."""
    check_current_mode(mode)
    if isinstance(rotor_currents_a, list) and isinstance(comm_power_w, float | int):
        # plain floats (the online per-sample path): the same sums
        volts_s = (
            vehicle.battery.nominal_voltage_v if pack_voltage_v is None else float(pack_voltage_v)
        )  # type: ignore[arg-type]
        other = vehicle.avionics.current_a
        if mode == "paper":
            return sum(rotor_currents_a) + comm_power_w / vehicle.comm.transceiver_voltage_v + other  # type: ignore[return-value]
        return (sum(rotor_powers_w) + comm_power_w) / volts_s + other  # type: ignore[arg-type,return-value]
    p_u = np.asarray(comm_power_w, dtype=float)
    if mode == "paper":
        motors = np.sum(np.asarray(rotor_currents_a, dtype=float), axis=-1)
        return motors + p_u / vehicle.comm.transceiver_voltage_v + vehicle.avionics.current_a
    volts = vehicle.battery.nominal_voltage_v if pack_voltage_v is None else pack_voltage_v
    power = np.sum(np.asarray(rotor_powers_w, dtype=float), axis=-1) + p_u
    return power / np.asarray(volts, dtype=float) + vehicle.avionics.current_a


def comm_current_a(
    vehicle: VehicleParams,
    comm_power_w: float,
    mode: CurrentMode = "paper",
    pack_voltage_v: float | None = None,
) -> float:
    """The comm load P_U as a battery current: P_U / e_tr (the paper's accounting) or
    P_U / V_pack (the power balance; e_nom when the pack voltage is unknown)."""
    if mode == "paper":
        return comm_power_w / vehicle.comm.transceiver_voltage_v
    volts = pack_voltage_v if pack_voltage_v else vehicle.battery.nominal_voltage_v
    return comm_power_w / volts


def battery_current_in_ratios(
    vehicle: VehicleParams,
    ratios: Sequence[float],
    avionics_a: float,
    speeds_rad_s: Sequence[float],
    accels_rad_s2: Sequence[float],
    spinning: Sequence[bool],
    mode: CurrentMode = "paper",
    pack_voltage_v: float | None = None,
) -> tuple[float, list[float]]:
    """The battery current (comm load left out) of a motor with these
    :func:`~uav_energy.model.motor.current_ratios` and this avionics current, and its
    gradient in (the four ratios, the avionics current): what an online fit of the current
    model needs. The paper's accounting is linear in them; the power balance
    (sum_r (R i_r^2 + kappa_E v_r i_r)) / V is differentiated."""
    rows = [
        current_regressors(v, a, on)
        for v, a, on in zip(speeds_rad_s, accels_rad_s2, spinning, strict=True)
    ]
    if mode == "paper":
        sums = [sum(col) for col in zip(*rows, strict=True)] if rows else [0.0] * 4
        return paper_current_from_regressor_sums(ratios, avionics_a, sums)
    m = vehicle.motor
    volts = pack_voltage_v if pack_voltage_v else vehicle.battery.nominal_voltage_v
    power = 0.0
    grad = [0.0] * 4
    for phi, v in zip(rows, speeds_rad_s, strict=True):
        i_r = sum(f * r for f, r in zip(phi, ratios, strict=True))
        back = m.back_emf_constant_v_s_rad * max(v, 0.0)
        power += m.resistance_ohm * i_r * i_r + back * i_r
        slope = 2.0 * m.resistance_ohm * i_r + back
        for k in range(4):
            grad[k] += slope * phi[k]
    return power / volts + avionics_a, [g / volts for g in grad] + [1.0]


def paper_current_from_regressor_sums(
    ratios: Sequence[float], avionics_a: float, sums: Sequence[float]
) -> tuple[float, list[float]]:
    """The paper's battery current (comm load left out) from the rotors' regressors summed
    (sum_r of :func:`~uav_energy.model.motor.current_regressors`: the turning rotors' count,
    sum v, sum v^2, sum dv/dt), and its gradient in (the four ratios, the avionics current).
    Linear in both: a time mean of the regressors gives the time mean of the current."""
    current = sum(g * r for g, r in zip(sums, ratios, strict=True)) + avionics_a
    return current, [*sums, 1.0]


def charge_current_a(vehicle: VehicleParams, harvested_power_w: ArrayLike) -> FloatArray:
    """i_ch = min(P0, P_ch) / e_nom: what DLC puts into the charging pack."""
    b = vehicle.battery
    if isinstance(harvested_power_w, float | int):
        return min(max(harvested_power_w, 0.0), b.max_charge_power_w) / b.nominal_voltage_v  # type: ignore[return-value]
    p0 = np.clip(np.asarray(harvested_power_w, dtype=float), 0.0, b.max_charge_power_w)
    return p0 / b.nominal_voltage_v


SQRT2 = float(np.sqrt(2.0))


def stage_battery_currents_a(
    vehicle: VehicleParams,
    rotor_speed_rad_s: float,
    mode: CurrentMode = "paper",
    comm_power_w: float = 0.0,
) -> FloatArray:
    """Battery discharge current in each of stages 1..5 of a leg flown at ``rotor_speed_rad_s``:
    attitude stages with rotors at (0, v/sqrt2, v/sqrt2, v), travel stages with four at v."""
    v = float(rotor_speed_rad_s)
    attitude = np.array([0.0, v / SQRT2, v / SQRT2, v])
    travel = np.full(4, v)
    speeds = np.stack([attitude, travel, attitude, travel, attitude])
    return discharge_current_a(vehicle, speeds, 0.0, comm_power_w, mode)


def hover_battery_current_a(
    vehicle: VehicleParams,
    hover_speed_rad_s: float,
    mode: CurrentMode = "paper",
    comm_power_w: float = 0.0,
) -> float:
    """Battery discharge current while hovering (four rotors at v_h) with a comm load."""
    return float(
        discharge_current_a(vehicle, np.full(4, hover_speed_rad_s), 0.0, comm_power_w, mode)
    )
