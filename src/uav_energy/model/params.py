"""Vehicle parameters: Table I of the paper as a named preset, and the profile layout.

Every value is SI and carries its unit in its name. The paper's own units are
converted here, at the edge, once:

- kappa_E = kappa_T = 9.5493 / kappa_V with kappa_V in rpm/V (i.e. 60/(2 pi kappa_V) V.s/rad);
- k_F = 4.5e-5 per *minute* -> 7.5e-7 per second;
- the laser attenuation alpha comes out per km with the visibility in km; keeping the
  visibility in metres gives alpha per metre directly (see :mod:`uav_energy.model.dlc`);
- the battery capacity B is in ampere-seconds (10 Ah = 36000 As).

Profiles (read and written as TOML by :mod:`uav_energy.profile_file`) have one table per group (``[airframe]``, ``[motor]``,
``[battery]``, ``[comm]``, ``[dlc]``) and a top-level ``name``; any value may be
overridden, an unknown key or an invalid value raises :class:`ParameterError`
naming the key and the file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from itertools import pairwise
from typing import Any

from uav_energy.errors import ParameterError

RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)
SECONDS_PER_MINUTE = 60.0
STANDARD_GRAVITY_M_S2 = 9.80665


def _require(key: str, ok: bool, reason: str) -> None:
    if not ok:
        raise ParameterError(key, reason)


SMALLEST_SI = 1e-12
LARGEST_SI = 1e12
"""A vehicle parameter in SI units lies within these magnitudes (Table I spans 5.5e-7 m to
36000 As): beyond them the model's products and quotients overflow or divide by nothing
(a torque constant of 1e-300, a rotor speed of 1e308) instead of giving an answer. The lower
bound is for the parameters that must be > 0 (they divide); one that may be 0 may be small."""


def _positive(obj: object, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        _require(
            name,
            math.isfinite(value) and SMALLEST_SI <= value <= LARGEST_SI,
            f"must be a finite number from {SMALLEST_SI:g} to {LARGEST_SI:g} (SI units), "
            f"got {value!r}",
        )


def _non_negative(obj: object, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        _require(
            name,
            math.isfinite(value) and 0 <= value <= LARGEST_SI,
            f"must be a finite number from 0 to {LARGEST_SI:g} (SI units), got {value!r}",
        )


def _finite(obj: object, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        _require(name, math.isfinite(value), f"must be a finite number, got {value!r}")


@dataclass(frozen=True)
class AirframeParams:
    """Rigid-body and rotor-lift parameters (Table I, Mozaffari's six-stage model)."""

    mass_kg: float = 1.3
    inertia_x_kg_m2: float = 0.081
    inertia_y_kg_m2: float = 0.081
    arm_length_m: float = 0.175
    """d': distance from any rotor to the centre of the UAV."""
    lift_coefficient_n_s2_rad2: float = 3.8305e-6
    """rho (varrho in the paper): thrust per rotor = rho v^2, in N/(rad/s)^2."""
    max_rotor_speed_rad_s: float = 1047.197
    """v_max: 10,000 rpm."""
    drag_area_m2: float = 0.1
    """C_d A for converting wind speed to wind force, F_w = 0.5 rho_air C_d A |u| u (not in
    the paper; 0.1 m^2 makes the paper's 5.8 N horizontal wind a 9.8 m/s wind)."""

    def __post_init__(self) -> None:
        _positive(self, *(f.name for f in fields(self)))

    @property
    def max_thrust_n(self) -> float:
        """F = 4 rho v_max^2, the largest total thrust of the four rotors."""
        return 4.0 * self.lift_coefficient_n_s2_rad2 * self.max_rotor_speed_rad_s**2

    @property
    def weight_n(self) -> float:
        return self.mass_kg * STANDARD_GRAVITY_M_S2


@dataclass(frozen=True)
class MotorParams:
    """Brushed-DC equivalent of one motor+propeller (Morbidi et al. 2016, E300 2212/920KV)."""

    resistance_ohm: float = 0.2
    back_emf_constant_v_s_rad: float = 9.5493 / 920.0
    """kappa_E = 9.5493 / kappa_V (kappa_V = 920 rpm/V)."""
    torque_constant_n_m_a: float = 9.5493 / 920.0
    """kappa_T = kappa_E for an ideal motor."""
    friction_torque_n_m: float = 0.04
    """T_f: Coulomb friction torque (needs no current at rest)."""
    drag_coefficient_n_m_s2_rad2: float = 2.2518e-8
    """kappa_0: aerodynamic drag torque = kappa_0 v^2."""
    viscous_damping_n_m_s_rad: float = 0.0002
    """D_f: viscous damping torque = D_f v."""
    rotor_inertia_kg_m2: float = 4.1904e-5
    """J: rotor + propeller inertia."""

    def __post_init__(self) -> None:
        _positive(self, "resistance_ohm", "back_emf_constant_v_s_rad", "torque_constant_n_m_a")
        _positive(self, "friction_torque_n_m")
        _non_negative(
            self, "drag_coefficient_n_m_s2_rad2", "viscous_damping_n_m_s_rad", "rotor_inertia_kg_m2"
        )

    @staticmethod
    def constants_from_kv(kv_rpm_per_v: float) -> float:
        """kappa_E = kappa_T in V.s/rad from a motor's kV rating in rpm/V."""
        if not (math.isfinite(kv_rpm_per_v) and kv_rpm_per_v > 0):
            raise ParameterError("kv_rpm_per_v", f"must be > 0, got {kv_rpm_per_v!r}")
        return RPM_PER_RAD_S / kv_rpm_per_v


OCV_CELL_MIN_V = 2.5
OCV_CELL_MAX_V = 4.5
"""An open-circuit cell voltage of a lithium cell lies within these (LiPo 3.0..4.2 V, LiHV
4.35 V, Li-ion 2.5 V empty): beyond them the curve is not of one cell (a pack's voltage
typed as a cell's)."""
OCV_CURVE_KEYS = ("ocv_cell_v", "ocv_soc")


def _check_ocv_curve(cell_v: tuple[float, ...], soc: tuple[float, ...]) -> None:
    """The OCV curve: both empty, or the same length (>= 2), the states of charge strictly
    increasing within [0, 1], the cell voltages strictly increasing within 2.5..4.5 V (the
    monitor reads the curve backwards: a flat or falling stretch has no single answer)."""
    if not cell_v and not soc:
        return
    _require(
        "ocv_soc",
        len(cell_v) == len(soc) and len(soc) >= 2,
        f"must have as many points as ocv_cell_v (at least 2), got {len(soc)} and {len(cell_v)}",
    )
    _require(
        "ocv_soc",
        all(math.isfinite(x) and 0.0 <= x <= 1.0 for x in soc)
        and all(b > a for a, b in pairwise(soc)),
        f"must be states of charge from 0 to 1, strictly increasing, got {list(soc)!r}",
    )
    _require(
        "ocv_cell_v",
        all(math.isfinite(v) and OCV_CELL_MIN_V <= v <= OCV_CELL_MAX_V for v in cell_v),
        f"must be cell voltages from {OCV_CELL_MIN_V:g} to {OCV_CELL_MAX_V:g} V (per cell, "
        f"not the pack's), got {list(cell_v)!r}",
    )
    _require(
        "ocv_cell_v",
        all(b > a for a, b in pairwise(cell_v)),
        f"must rise strictly with ocv_soc (a flat or falling stretch cannot be read back), "
        f"got {list(cell_v)!r}",
    )


@dataclass(frozen=True)
class BatteryParams:
    """One LiPo pack as a Kinetic Battery Model (Jongerden & Haverkort)."""

    capacity_as: float = 36000.0
    """B: 10 Ah."""
    splitting_factor: float = 0.8
    """omega (c in Jongerden): fraction of the charge in the available well, in (0, 1)."""
    rate_constant_per_s: float = 4.5e-5 / SECONDS_PER_MINUTE
    """k_F: Table I gives 4.5e-5 per minute."""
    nominal_voltage_v: float = 11.1
    """e_nom = 3 x 3.7 V (3S)."""
    max_charge_current_a: float = 10.0
    """I_ch: constant charging current (the paper's WPT phase 1)."""
    internal_resistance_ohm: float = 0.0
    """Not in the paper; for voltage-sag estimates (calibration). 0 = ideal source."""
    ocv_cell_v: tuple[float, ...] = ()
    """Optional open-circuit voltage curve, per cell (V), at the states of charge ``ocv_soc``
    (the available well's fill y1 / (omega B), 0..1, increasing): :mod:`.voltage`
    interpolates it. Empty: the linear 3.3 V .. 4.2 V default."""
    ocv_soc: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        _positive(self, "capacity_as", "nominal_voltage_v")
        _non_negative(
            self, "rate_constant_per_s", "max_charge_current_a", "internal_resistance_ohm"
        )
        _check_ocv_curve(self.ocv_cell_v, self.ocv_soc)
        s = self.splitting_factor
        _require(
            "splitting_factor",
            math.isfinite(s) and 0.0 < s < 1.0,
            f"must be in (0, 1) exclusive, got {s!r}",
        )

    @property
    def max_charge_power_w(self) -> float:
        """P_ch = I_ch e_nom, the most a charging pack accepts."""
        return self.max_charge_current_a * self.nominal_voltage_v


@dataclass(frozen=True)
class CommParams:
    """Communication load: P_U = sum of P_u over the served nodes, drawn at e_tr."""

    power_per_node_w: float = 0.1
    transceiver_voltage_v: float = 1.0
    """e_tr: the paper's i_comm = P_U / e_tr."""

    def __post_init__(self) -> None:
        _non_negative(self, "power_per_node_w")
        _positive(self, "transceiver_voltage_v")


@dataclass(frozen=True)
class AvionicsParams:
    """What the rest of the vehicle draws from the flying pack (not in the paper, which
    counts only the motors and the radio): the flight controller, companion computer,
    gimbal, and the ESCs' own losses. A constant current on top of the motors'; ``calibrate``
    fits it (the gap between the battery current and the ESC sum) and the monitor learns it
    from the measured battery current (on a real PX4 log it is ~29 A)."""

    current_a: float = 0.0

    def __post_init__(self) -> None:
        _non_negative(self, "current_a")


@dataclass(frozen=True)
class DlcParams:
    """Distributed laser charging (Zhang et al. 2018): curve fit and attenuation."""

    a1: float = 0.445
    b1_w: float = -0.75
    a2: float = 0.5441
    b2_w: float = -0.231
    sigma: float = 3.92
    """Kim's constant (3.91 in the literature; Table I prints 3.92)."""
    chi_m: float = 550e-9
    visibility_m: float = 3000.0
    """kappa = 3 km."""
    wavelength_m: float = 810e-9
    size_distribution: float = 0.82
    """rho (particle size distribution exponent); not the lift coefficient."""

    def __post_init__(self) -> None:
        _finite(self, "b1_w", "b2_w", "size_distribution")
        _positive(self, "a1", "a2", "sigma", "chi_m", "visibility_m", "wavelength_m")


@dataclass(frozen=True)
class VehicleParams:
    """Everything the model needs about one vehicle."""

    name: str = "phantom2-e300"
    airframe: AirframeParams = field(default_factory=AirframeParams)
    motor: MotorParams = field(default_factory=MotorParams)
    battery: BatteryParams = field(default_factory=BatteryParams)
    comm: CommParams = field(default_factory=CommParams)
    avionics: AvionicsParams = field(default_factory=AvionicsParams)
    dlc: DlcParams = field(default_factory=DlcParams)
    pack_count: int = 2
    """The experiment flies two packs: one discharges while WPT recharges the other."""

    def __post_init__(self) -> None:
        _require(
            "pack_count",
            isinstance(self.pack_count, int) and self.pack_count >= 1,
            f"must be an integer >= 1, got {self.pack_count!r}",
        )


PHANTOM2_E300 = VehicleParams()
"""Table I: DJI Phantom 2 with the E300 propulsion system, two 3S 10 Ah packs."""

PRESETS: dict[str, VehicleParams] = {PHANTOM2_E300.name: PHANTOM2_E300}

_GROUPS: dict[str, type] = {
    "airframe": AirframeParams,
    "motor": MotorParams,
    "battery": BatteryParams,
    "comm": CommParams,
    "avionics": AvionicsParams,
    "dlc": DlcParams,
}

# Convenience keys a profile may use instead of the SI field (converted here, at the edge).
_ALIASES: dict[tuple[str, str], tuple[str, ...]] = {
    ("motor", "kv_rpm_per_v"): ("back_emf_constant_v_s_rad", "torque_constant_n_m_a"),
    ("battery", "capacity_mah"): ("capacity_as",),
    ("battery", "rate_constant_per_min"): ("rate_constant_per_s",),
    ("airframe", "max_rotor_speed_rpm"): ("max_rotor_speed_rad_s",),
}


def _convert_alias(group: str, key: str, value: float) -> float:
    if key == "kv_rpm_per_v":
        return MotorParams.constants_from_kv(value)
    if key == "capacity_mah":
        return value * 3.6
    if key == "rate_constant_per_min":
        return value / SECONDS_PER_MINUTE
    if key == "max_rotor_speed_rpm":
        return value / RPM_PER_RAD_S
    raise AssertionError(f"no conversion for {group}.{key}")


def _number(key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParameterError(key, f"must be a number, got {type(value).__name__} {value!r}")
    return float(value)


def _numbers(key: str, value: Any) -> tuple[float, ...]:
    if not isinstance(value, list | tuple):
        raise ParameterError(
            key, f"must be a list of numbers, got {type(value).__name__} {value!r}"
        )
    return tuple(_number(key, v) for v in value)


def with_overrides(base: VehicleParams, data: dict[str, Any]) -> VehicleParams:
    """``base`` with the values of a profile mapping applied (the TOML layout).

    Raises :class:`ParameterError` naming ``group.key`` for an unknown key,
    a wrong type or an invalid value.
    """
    top: dict[str, Any] = {}
    for key, value in data.items():
        if key == "name":
            if not isinstance(value, str) or not value:
                raise ParameterError("name", f"must be a non-empty string, got {value!r}")
            top["name"] = value
        elif key == "pack_count":
            if isinstance(value, bool) or not isinstance(value, int):
                raise ParameterError("pack_count", f"must be an integer, got {value!r}")
            top["pack_count"] = value
        elif key in _GROUPS:
            if not isinstance(value, dict):
                raise ParameterError(key, f"must be a table [{key}], got {type(value).__name__}")
            top[key] = _group_with(key, getattr(base, key), value)
        else:
            known = ", ".join(["name", "pack_count", *_GROUPS])
            raise ParameterError(key, f"unknown key (known: {known})")
    return replace(base, **top)


def _group_with(group: str, current: Any, values: dict[str, Any]) -> Any:
    names = {f.name for f in fields(current)}
    changes: dict[str, Any] = {}
    for key, value in values.items():
        dotted = f"{group}.{key}"
        if group == "battery" and key in OCV_CURVE_KEYS:
            changes[key] = _numbers(dotted, value)
        elif (group, key) in _ALIASES:
            converted = _convert_alias(group, key, _number(dotted, value))
            for target in _ALIASES[(group, key)]:
                changes[target] = converted
        elif key in names:
            changes[key] = _number(dotted, value)
        else:
            aliases = [k for (g, k) in _ALIASES if g == group]
            known = ", ".join(sorted(names | set(aliases)))
            raise ParameterError(dotted, f"unknown key (known in [{group}]: {known})")
    try:
        return replace(current, **changes)
    except ParameterError as err:
        raise ParameterError(f"{group}.{err.key}", err.reason) from None


def to_profile_dict(params: VehicleParams) -> dict[str, Any]:
    """The TOML layout of ``params`` (every SI field), for writing a profile."""
    out: dict[str, Any] = {"name": params.name, "pack_count": params.pack_count}
    for group in _GROUPS:
        obj = getattr(params, group)
        values = {f.name: getattr(obj, f.name) for f in fields(obj)}
        if group == "battery":
            for key in OCV_CURVE_KEYS:  # optional: written only when given, as lists
                values[key] = list(values[key])
                if not values[key]:
                    del values[key]
        out[group] = values
    return out
