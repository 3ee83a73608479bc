"""The margin over wind speed and direction (``plan --wind-sweep``): the mission priced and
flown on the packs (:func:`~.pricing.price_legs`, :func:`~.pricing.margin_s`) in a steady
wind of every swept speed from every swept direction.

Each point is what ``plan --wind S@FROM`` gives for the totals, the verdict and the margin
(the point of no return and the pack search are left out: a point costs ~20 ms). A wind too
strong for a leg (the thrust cannot hold against it) is a point that cannot be flown, not an
error. The feasibility boundary over a direction is the highest swept speed up to which
every speed flies the mission with the reserve.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from uav_energy.errors import InfeasibleError, InputError
from uav_energy.missions.mission import Mission
from uav_energy.model.load import CurrentMode
from uav_energy.model.params import VehicleParams
from uav_energy.planner.pricing import margin_s, price_legs, reserve_as
from uav_energy.planner.wind import MAX_WIND_M_S, Wind

MAX_POINTS = 20_000
"""More points than this (~7 min) is a typo, not a sweep."""


@dataclass(frozen=True)
class SweepPoint:
    speed_m_s: float
    from_deg: float
    flyable: bool
    """Every leg can be flown in this wind (the thrust exceeds the external force)."""
    feasible: bool
    margin_s: float | None
    """As ``plan``'s (inf: unbounded); None when a leg cannot be flown."""
    total_time_s: float | None
    total_charge_as: float | None


@dataclass(frozen=True)
class WindSweep:
    speeds_m_s: tuple[float, ...]
    directions_deg: tuple[float, ...]
    points: tuple[SweepPoint, ...]
    """Speed-major: every direction of the first speed, then of the next."""
    packs: int
    reserve_as: float

    def at(self, i_speed: int, i_direction: int) -> SweepPoint:
        return self.points[i_speed * len(self.directions_deg) + i_direction]

    def boundary_m_s(self) -> list[float | None]:
        """Per direction, the highest swept speed up to which every swept speed is feasible;
        None: not feasible even at the lowest."""
        out: list[float | None] = []
        for j in range(len(self.directions_deg)):
            best = None
            for i, s in enumerate(self.speeds_m_s):
                if not self.at(i, j).feasible:
                    break
                best = s
            out.append(best)
        return out

    def opposite_difference_s(self) -> float | None:
        """The largest margin difference between a wind and the same wind from the opposite
        direction, over the grid (None: no direction has its opposite in the sweep). The
        six-stage model prices a head and a tail wind alike (docs/planning.md)."""
        dirs = [round(d % 360.0, 9) for d in self.directions_deg]
        worst: float | None = None
        for j, d in enumerate(dirs):
            opp = round((d + 180.0) % 360.0, 9)
            if opp not in dirs:
                continue
            k = dirs.index(opp)
            for i in range(len(self.speeds_m_s)):
                a, b = self.at(i, j).margin_s, self.at(i, k).margin_s
                if a is None or b is None or not (math.isfinite(a) and math.isfinite(b)):
                    continue
                worst = max(worst or 0.0, abs(a - b))
        return worst


def sweep_axes(
    max_speed_m_s: float, speed_step_m_s: float, direction_step_deg: float
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Speeds 0, step, .. max (max included) and directions 0, step, .. below 360."""
    if not (math.isfinite(max_speed_m_s) and 0.0 <= max_speed_m_s <= MAX_WIND_M_S):
        raise InputError(
            f"--sweep-max-speed must be 0..{MAX_WIND_M_S:g} m/s, got {max_speed_m_s!r}"
        )
    if not (math.isfinite(speed_step_m_s) and speed_step_m_s > 0.0):
        raise InputError(f"--sweep-speed-step must be > 0 m/s, got {speed_step_m_s!r}")
    if not (math.isfinite(direction_step_deg) and 0.0 < direction_step_deg <= 180.0):
        raise InputError(
            f"--sweep-direction-step must be in (0, 180] deg, got {direction_step_deg!r}"
        )
    n_s = math.floor(max_speed_m_s / speed_step_m_s + 1e-9)
    speeds = [round(i * speed_step_m_s, 9) for i in range(n_s + 1)]
    if max_speed_m_s - speeds[-1] > 1e-9:
        speeds.append(max_speed_m_s)
    n_d = math.ceil(360.0 / direction_step_deg - 1e-9)
    dirs = [round(j * direction_step_deg, 9) for j in range(n_d) if j * direction_step_deg < 360.0]
    if len(speeds) * len(dirs) > MAX_POINTS:
        raise InputError(
            f"--wind-sweep: {len(speeds)} speeds x {len(dirs)} directions is more than "
            f"{MAX_POINTS} points",
            hint="take a larger --sweep-speed-step or --sweep-direction-step",
        )
    return tuple(speeds), tuple(dirs)


def sweep_wind(
    mission: Mission,
    vehicle: VehicleParams,
    speeds_m_s: Sequence[float],
    directions_deg: Sequence[float],
    *,
    packs: int | None = None,
    reserve_fraction: float | None = None,
    current_mode: CurrentMode = "paper",
    progress: Callable[[int, int], None] | None = None,
) -> WindSweep:
    """The margin of ``mission`` in a steady wind of every speed from every direction."""
    if mission.external_force_n is not None:
        raise InputError(
            f"--wind-sweep: mission '{mission.name}' gives its external force verbatim "
            "(external_force_n, gravity included); a wind cannot be added to it",
            hint="use a mission with wind_force_n, or none",
        )
    n = vehicle.pack_count if packs is None else packs
    reserve = reserve_as(vehicle, reserve_fraction)
    total = len(speeds_m_s) * len(directions_deg)
    points: list[SweepPoint] = []
    for s in speeds_m_s:
        for d in directions_deg:
            try:
                legs = price_legs(
                    mission,
                    vehicle,
                    packs=n,
                    reserve=reserve,
                    wind=Wind(float(s), float(d)),
                    current_mode=current_mode,
                )
            except InfeasibleError:
                points.append(SweepPoint(float(s), float(d), False, False, None, None, None))
            else:
                points.append(
                    SweepPoint(
                        float(s),
                        float(d),
                        True,
                        legs.end.failed_at_s is None,
                        margin_s(legs),
                        legs.total.time_s,
                        legs.total.charge_as,
                    )
                )
            if progress is not None:
                progress(len(points), total)
    return WindSweep(
        tuple(map(float, speeds_m_s)), tuple(map(float, directions_deg)), tuple(points), n, reserve
    )
