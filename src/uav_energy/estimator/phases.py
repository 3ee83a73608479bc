"""Flight phases: the rule that classifies an instant of a flight by the vehicle's motion
(hover, cruise, climb, descent), and the frozen records of a flight's tally
(:class:`~uav_energy.sinks.phase_tally.PhaseTally`; docs/phases.md).

- **hover**: horizontal speed below :data:`HOVER_HORIZONTAL_M_S` and vertical speed below
  :data:`HOVER_VERTICAL_M_S` in magnitude;
- **climb** / **descent**: otherwise, a vertical speed of at least :data:`CLIMB_M_S` up /
  down (a climbing or descending cruise counts as climb / descent: the potential energy is
  what it costs beyond a level cruise);
- **cruise**: the rest (moving horizontally, level within +-0.5 m/s).
"""

from __future__ import annotations

from dataclasses import dataclass, field

PHASES = ("hover", "cruise", "climb", "descent")
HOVER_HORIZONTAL_M_S = 1.0
HOVER_VERTICAL_M_S = 0.5
CLIMB_M_S = 0.5


def phase_of(vh_m_s: float, vz_m_s: float) -> str:
    """The phase of one instant from its horizontal speed and vertical velocity (up > 0)."""
    if vh_m_s < HOVER_HORIZONTAL_M_S and abs(vz_m_s) < HOVER_VERTICAL_M_S:
        return "hover"
    if vz_m_s >= CLIMB_M_S:
        return "climb"
    if vz_m_s <= -CLIMB_M_S:
        return "descent"
    return "cruise"


@dataclass(frozen=True)
class PhaseFigures:
    """One phase of a flight: measured (None where the log has no battery report) and the
    model's figures."""

    time_s: float
    energy_j: float | None
    charge_as: float | None
    mean_current_a: float | None
    mean_power_w: float | None
    model_energy_j: float | None
    model_charge_as: float | None


@dataclass(frozen=True)
class FlightTally:
    """What :class:`PhaseTally` found: the airborne figures, per phase, and what the stream
    said of the vehicle (its parameters of interest, its type, the ESC channels seen)."""

    phases: dict[str, PhaseFigures] | None
    """None without position samples (then ``why_no_phases``)."""
    airborne_s: float
    airborne_from: str
    distance_m: float | None
    energy_j: float | None
    charge_as: float | None
    model_energy_j: float
    model_charge_as: float
    measured_s: float
    """Of the airborne time, how much had a battery report (current) to hold."""
    ended_landed: bool
    """The log ends disarmed after an airborne time (landed and disarmed)."""
    why_no_phases: str = ""
    system_id: int | None = None
    vehicle_type: int | None = None
    params: dict[str, float] = field(default_factory=dict)
    esc_channels: int = 0
    max_voltage_v: float | None = None
