"""What the monitor is told about the vehicle and the flight (everything has a default)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from uav_energy.errors import ParameterError
from uav_energy.missions.mission import Mission
from uav_energy.model.load import CurrentMode, check_current_mode
from uav_energy.model.params import PHANTOM2_E300, VehicleParams

Vec3 = tuple[float, float, float]

DEFAULT_STALE_AFTER_S = {"rotors": 1.0, "battery": 3.0, "position": 2.0, "heartbeat": 3.0}


@dataclass(frozen=True)
class MonitorConfig:
    vehicle: VehicleParams = PHANTOM2_E300
    current_mode: CurrentMode = "paper"
    pack_count: int | None = None
    """None: the vehicle profile's."""
    reserve_fraction: float | None = None
    """Reserve as a fraction of the available well omega B of a pack; None = the vehicle's
    own low-battery threshold from its parameters, else 0.10 (:mod:`.reserve`)."""
    safety_factor: float = 1.2
    safety_margin_s: float = 60.0
    """Return home when remaining time < safety_factor x return time + margin: PX4's form
    (RTL_TIME_FACTOR x time estimate + RTL_TIME_MARGIN), not its defaults (1.1 and 100 s
    there); ours are kept so that the bundled logs' predictions stay what they were."""
    load_tau_s: float = 50.0
    """Averaging time of the load that 'remaining flight time at the current load' uses
    (PX4 averages the measured current over 50 s for its estimate)."""
    accel_tau_s: float = 0.2
    """Low-pass time constant of the rotor acceleration estimate dv/dt."""
    prediction_period_s: float = 0.1
    mission_period_s: float = 1.0
    """The remaining mission is re-priced at this period of source time."""
    min_evidence_s: float = 5.0
    """Below this much data the band says "insufficient data" instead of guessing."""
    stale_after_s: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_STALE_AFTER_S))
    comm_power_w: float | None = None
    """P_U while hovering at a waypoint; None = the mission's, else 0."""
    travel_comm_power_w: float | None = None
    external_force_n: Vec3 | None = None
    """F_e (gravity included) if known; else gravity + the wind from WIND/WIND_COV."""
    dlc_source_m: Vec3 | None = None
    dlc_source_power_w: float | None = None
    """None: at the eq. DLC2 bound."""
    system_id: int | None = None
    """Follow this system; None = the first vehicle heartbeat (or the first data)."""
    pole_pairs: int = 1
    mission: Mission | None = None
    """A mission file the user gave (waypoints and comm loads); MAVLink items override
    its waypoints when they arrive."""
    return_target: str = "home"
    """"home" or "dlc": where the safe-return check flies to."""
    adapt: bool | None = None
    """Learn the vehicle from its measurements (the current model against the measured
    battery current, the packs from their reports); None = on once a measured current or a
    pack report arrives, False = trust the profile."""

    rotor_source: str = "auto"
    """Which rung of rotor-speed sources may drive the load: "auto" (the best the data
    has), "commands" (no ESC rpm), "thrust" (neither rpm nor commands), "current" (the
    measured current only, as a flight stack)."""

    def __post_init__(self) -> None:
        check_current_mode(self.current_mode)
        if self.rotor_source not in ("auto", "commands", "thrust", "current"):
            raise ParameterError(
                "rotor_source",
                f"must be auto, commands, thrust or current, got {self.rotor_source!r}",
            )
        for name in (
            "safety_factor",
            "load_tau_s",
            "accel_tau_s",
            "prediction_period_s",
            "mission_period_s",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ParameterError(name, f"must be > 0, got {v!r}")
        if self.reserve_fraction is not None and not 0.0 <= self.reserve_fraction < 1.0:
            raise ParameterError(
                "reserve_fraction", f"must be in [0, 1), got {self.reserve_fraction!r}"
            )
        if self.return_target not in ("home", "dlc"):
            raise ParameterError(
                "return_target", f"must be home or dlc, got {self.return_target!r}"
            )

    @property
    def reserve_as(self) -> float:
        """The reserve of the profile's pack at the given fraction (or the default one; the
        monitor also reads the vehicle's own threshold, :mod:`.reserve`)."""
        b = self.vehicle.battery
        frac = 0.10 if self.reserve_fraction is None else self.reserve_fraction
        return frac * b.splitting_factor * b.capacity_as
