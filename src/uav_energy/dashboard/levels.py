"""How serious the monitor's numbers are (ok / warning / critical), by the thresholds of
:class:`DashboardConfig`, and how numbers are written on screen. Pure functions of the
monitor's records; the dashboard's only "logic"."""

from __future__ import annotations

import math
from dataclasses import dataclass

from uav_energy.dashboard.config import DashboardConfig
from uav_energy.estimator.prediction import Prediction

OK = "ok"
WARNING = "warning"
CRITICAL = "critical"
UNKNOWN = "unknown"
_RANK = {UNKNOWN: 0, OK: 1, WARNING: 2, CRITICAL: 3}
COLOUR = {OK: "green", WARNING: "yellow", CRITICAL: "red", UNKNOWN: "grey62"}


ENERGY_LEVEL = {
    "ok": OK,
    "warning": WARNING,
    "critical": CRITICAL,
    "empty": CRITICAL,
    "unknown": UNKNOWN,
}
"""The monitor's energy_status as a dashboard level."""


def has_model_current(p: Prediction) -> bool:
    """Whether the monitor has a load: rotor speeds to compute its battery current from, or
    the measured current (current only)."""
    if p.load_source:
        return p.load_source != "none"
    return not (p.data_status == "no rotor data" or "rotors: no data" in p.data_status)


def worst(*levels: str) -> str:
    return max(levels, key=lambda lv: _RANK[lv], default=UNKNOWN)


def remaining_level(p: Prediction | None, cfg: DashboardConfig) -> str:
    """Remaining flight time: critical below ``critical_remaining_s`` or once the monitor
    latched return-now, warning below ``warning_remaining_s``."""
    if p is None:
        return UNKNOWN
    if p.return_now:
        return CRITICAL
    r = p.remaining_flight_time_s
    if r is None:
        return OK if p.data_status == "ok" else UNKNOWN  # ok with no end in sight: charging
    if r < cfg.critical_remaining_s:
        return CRITICAL
    if r < cfg.warning_remaining_s:
        return WARNING
    return OK


def mission_level(p: Prediction | None, cfg: DashboardConfig) -> str:
    """Mission: critical when the monitor says it cannot be finished with the reserve,
    warning when the completion margin is below ``warning_margin_s``."""
    if p is None or p.mission_feasible is None:
        return UNKNOWN
    if not p.mission_feasible:
        return CRITICAL
    if p.mission_margin_s is not None and p.mission_margin_s < cfg.warning_margin_s:
        return WARNING
    return OK


def return_level(p: Prediction | None, cfg: DashboardConfig) -> str:
    """Safe return: critical once return-now is latched, warning when the return margin is
    below the warning margin, ok otherwise."""
    if p is None:
        return UNKNOWN
    if p.return_now:
        return CRITICAL
    if p.return_margin_s is None:
        return UNKNOWN
    return WARNING if p.return_margin_s < cfg.warning_margin_s else OK


@dataclass(frozen=True)
class ForcedReturn:
    """The time until the monitor's safe-return check forces the return, as PX4's
    remaining-flight-time failsafe compares them: remaining flight time (to empty, at the
    averaged load) against the return time with its factor and margin."""

    in_s: float | None
    """remaining - (safety factor x return time + safety margin): the monitor's
    ``return_margin_s``; None when it cannot say (``why``)."""
    remaining_s: float | None
    safe_return_s: float | None
    """safety factor x return time + safety margin (PX4's ``safe_time_estimate``)."""
    return_time_s: float | None
    level: str
    why: str = ""
    """Why ``in_s`` is None."""


def forced_return(p: Prediction | None, cfg: DashboardConfig) -> ForcedReturn:
    """The forced-return figure of a prediction and why it is n/a when it is."""
    if p is None:
        return ForcedReturn(None, None, None, None, UNKNOWN, "waiting for data")
    level = return_level(p, cfg)
    r, t_ret, margin = p.remaining_flight_time_s, p.return_time_s, p.return_margin_s
    if margin is not None and r is not None:
        return ForcedReturn(margin, r, r - margin, t_ret, level)
    if t_ret is None:
        why = "no return estimate (no home or position yet)"
    elif not has_model_current(p):
        why = "no load (no rpm, motor commands or current)"
    elif r is None and p.data_status == "ok":
        why = "none: charging faster than flying"
    else:
        why = f"no remaining flight time ({p.data_status})"
    return ForcedReturn(None, r, None, t_ret, level, why)


def overall_level(p: Prediction | None, cfg: DashboardConfig) -> str:
    energy = UNKNOWN if p is None else ENERGY_LEVEL.get(p.energy_status, UNKNOWN)
    return worst(remaining_level(p, cfg), mission_level(p, cfg), return_level(p, cfg), energy)


# --- numbers as text ---------------------------------------------------------------------------
def clock(seconds: float | None) -> str:
    """m:ss (or h:mm:ss) for durations; "--:--" when unknown."""
    if seconds is None or not math.isfinite(seconds):
        return "--:--"
    sign = "-" if seconds < 0 else ""
    s = round(abs(seconds))
    h, rem = divmod(s, 3600)
    m, sec = divmod(rem, 60)
    return f"{sign}{h}:{m:02d}:{sec:02d}" if h else f"{sign}{m}:{sec:02d}"


def num(value: float | None, unit: str = "", digits: int = 1, *, signed: bool = False) -> str:
    """A number with its unit, "n/a" when unknown, "inf" when unbounded."""
    if value is None:
        return "n/a"
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    if math.isnan(value):
        return "n/a"
    text = f"{value:+.{digits}f}" if signed else f"{value:.{digits}f}"
    return f"{text} {unit}" if unit else text


def seconds(value: float | None, digits: int = 0, *, signed: bool = False) -> str:
    return num(value, "s", digits, signed=signed)


def age(value: float | None) -> str:
    """A sample's age: 0.3 s, 12 s, 4 min."""
    if value is None:
        return "-"
    if value < 10:
        return f"{value:.1f} s"
    if value < 120:
        return f"{value:.0f} s"
    return f"{value / 60:.0f} min"


AUTOPILOTS = {0: "generic", 3: "ArduPilot", 4: "OpenPilot", 8: "none", 12: "PX4", 19: "Reflex"}
"""MAV_AUTOPILOT values a user is likely to meet (the rest are shown as numbers)."""


def autopilot_name(value: int | None) -> str:
    if value is None:
        return "?"
    return AUTOPILOTS.get(value, f"#{value}")
