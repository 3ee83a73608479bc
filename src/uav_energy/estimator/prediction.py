"""What the monitor says: predictions, per-motor state, battery wells and alerts, as plain
records. Times in s, charges in As, currents in A, powers in W, energies in J. ``None``
means "cannot say" (too little data, no mission, no DLC source), never a guess; NaN never
leaves the monitor."""

from __future__ import annotations

from dataclasses import dataclass, field

from uav_energy.records import fast_init

INF = float("inf")


def _json_number(x: float) -> float | None:
    """``x``, or None when it is NaN or infinite (JSON has neither)."""
    return x if -INF < x < INF else None


@fast_init
@dataclass(frozen=True)
class Band:
    low: float
    high: float


@fast_init
@dataclass(frozen=True)
class Prediction:
    time_ns: int
    """Source time of the newest sample this prediction used (Unix ns)."""
    elapsed_s: float
    """Since the first sample of the flight."""
    data_status: str
    """Whether the inputs support a prediction: "ok", "insufficient data", "no rotor data",
    "stale: rotors, battery". Says nothing about the energy left (:attr:`energy_status`)."""
    energy_status: str
    """What the energy left means, from the remaining time against the reserve and the
    return: "ok", "warning", "critical", "empty", or "unknown" when the data cannot say
    (:attr:`data_status` says why). See :func:`energy_status`."""

    remaining_flight_time_s: float | None
    remaining_flight_time_to_reserve_s: float | None
    remaining_flight_time_band_s: Band | None
    predicted_flight_end_s: float | None
    """elapsed + remaining: the predicted total flight time since the first sample."""

    mission_remaining_time_s: float | None
    mission_remaining_energy_j: float | None
    mission_remaining_charge_as: float | None
    mission_feasible: bool | None
    mission_margin_s: float | None
    """Hover endurance (to the reserve) left when the mission ends; negative: the reserve is
    reached this many seconds before the mission ends."""
    mission_margin_band_s: Band | None

    return_time_s: float | None
    return_charge_as: float | None
    return_margin_s: float | None
    """remaining flight time - (safety factor x return time + safety margin)."""
    return_now: bool
    """Latched once the margin went negative."""

    available_charge_as: float
    bound_charge_as: float
    state_of_charge: float
    active_pack: int
    battery_current_a: float
    """Model battery current now."""
    load_current_a: float
    """The averaged load the remaining time uses."""
    measured_current_a: float | None
    current_error_a: float | None
    """Running mean of model - measured battery current."""
    consumed_model_as: float
    consumed_measured_as: float | None
    consumed_error_as: float | None

    dlc_distance_m: float | None
    dlc_harvested_power_w: float
    dlc_required_source_power_w: float | None
    dlc_required_source_power_feasible: bool | None
    """Within the eq. DLC2 bound at the current distance."""
    dlc_charging_time_needed_s: float | None
    dlc_max_source_distance_m: float | None

    stale: tuple[str, ...] = ()
    load_source: str = ""
    """The rung the load came from: "esc rpm", "motor commands", "current only" or "none"
    (:mod:`~uav_energy.estimator.load_source`)."""

    def nan_fields(self) -> list[str]:
        """The fields (and band ends) that are NaN: none, in any prediction the monitor
        makes. (``export_dict`` writes NaN as null like any non-finite number, so a check
        on it could not see one.)"""
        out = []
        for name in self.__dataclass_fields__:
            v = getattr(self, name)
            if isinstance(v, Band):
                out += [f"{name}_{end}" for end, x in (("low", v.low), ("high", v.high)) if x != x]
            elif isinstance(v, float) and v != v:
                out.append(name)
        return out

    def export_dict(self) -> dict[str, object]:
        """Flat fields for the MCAP export (Foxglove plots flat numbers best); a number
        that is not finite (an unbounded distance) is written as null."""
        d: dict[str, object] = {}
        for name, v in self.__dict__.items():  # the fields, in their order
            kind = type(v)
            if kind is float:
                d[name] = v if -INF < v < INF else None
            elif kind is Band:
                d[f"{name}_low"] = _json_number(v.low)
                d[f"{name}_high"] = _json_number(v.high)
            elif kind is tuple:
                d[name] = list(v)
            else:
                d[name] = v
        return d


ENERGY_STATUSES = ("unknown", "ok", "warning", "critical", "empty")


def energy_status(
    *,
    have_model_current: bool,
    enough_evidence: bool,
    empty: bool,
    return_now: bool,
    remaining_to_reserve_s: float | None,
    return_margin_s: float | None,
    mission_feasible: bool | None,
    safety_margin_s: float,
) -> str:
    """The energy verdict, only from evidence:

    - "unknown": no model current (no rotor data) or too little of it yet;
    - "empty": the available charge is exhausted;
    - "critical": return now (latched), or the reserve is reached;
    - "warning": the mission cannot be finished with the reserve, or the return margin
      is below the safety margin (return-now is near), or with no return priced (no
      position or home) less than the safety margin is left before the reserve;
    - "ok" otherwise."""
    if empty:
        return "empty"
    if not (have_model_current and enough_evidence):
        return "unknown"
    if return_now or (remaining_to_reserve_s is not None and remaining_to_reserve_s <= 0.0):
        return "critical"
    if mission_feasible is False:
        return "warning"
    if return_margin_s is not None:
        return "warning" if return_margin_s < safety_margin_s else "ok"
    if remaining_to_reserve_s is not None and remaining_to_reserve_s < safety_margin_s:
        return "warning"
    return "ok"


@fast_init
@dataclass(frozen=True)
class MotorState:
    """Each motor now: the record of /energy/motors, exported by its fields (non-finite
    numbers as null)."""

    time_ns: int
    speeds_rad_s: tuple[float, ...]
    accels_rad_s2: tuple[float, ...]
    currents_a: tuple[float, ...]
    voltages_v: tuple[float, ...]
    powers_w: tuple[float, ...]
    hover_speed_rad_s: float
    measured_currents_a: tuple[float, ...] = ()


@fast_init
@dataclass(frozen=True)
class PackWells:
    """The packs' wells now: the record of /energy/battery, exported by its fields."""

    time_ns: int
    available_charge_as: tuple[float, ...]
    bound_charge_as: tuple[float, ...]
    roles: tuple[str, ...]
    capacity_as: float
    splitting_factor: float


@fast_init
@dataclass(frozen=True)
class Alert:
    time_ns: int
    elapsed_s: float
    kind: str
    severity: str
    """"warning" | "critical"."""
    message: str


@dataclass
class Counters:
    """What the monitor refused or noticed, by reason (reported, never silent)."""

    samples: int = 0
    time_backwards: int = 0
    foreign_system: int = 0
    other_systems: dict[int, int] = field(default_factory=dict)
    """Samples from each system id not followed."""
    unknown_rotor_values: int = 0
    mission_items: int = 0
    reasons: dict[str, int] = field(default_factory=dict)

    def note(self, reason: str) -> None:
        self.reasons[reason] = self.reasons.get(reason, 0) + 1
